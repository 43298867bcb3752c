"""Readings -> intervals -> group frequencies (model.md sections 2 and 10.1), in one place.

The interval indices are also the discretised state of the Q-learning baseline
(3^5 x 4 x 4 = 3,888 states).
"""
import bisect
import math

import numpy as np

from sim_node.observation import PX_PER_M, Observation, TARGET_RANGE_PX

ULTRASONIC_EDGES_PX = (100.0, 200.0)          # 0-99, 100-199, 200-300 px
TARGET_DISTANCE_EDGES_PX = tuple(TARGET_RANGE_PX * k / 4 for k in (1, 2, 3))
N_ULTRASONIC_INTERVALS = 3
N_DISTANCE_INTERVALS = 4
N_REGIONS = 4
# Ultrasonic beams, right to left (-90, -45, 0, +45, +90 degrees): which side each is on.
RIGHT_BEAMS, FRONT_BEAM, LEFT_BEAMS = (0, 1), 2, (3, 4)
# The front beam's groups by NetworkConfig.front_code: the paper's one group, or a pair
# that names the side the obstacle ahead is on (model.md section 10.1).
FRONT_GROUPS = {'one_group': ('us_front',), 'sided': ('us_front_right', 'us_front_left')}
# The target's groups by NetworkConfig.target_code: the paper's one angle group, or the
# two of a bearing pair (model.md section 10.1).
TARGET_GROUPS = {'region_rate': ('target_distance', 'target_angle'),
                 'bearing_pair': ('target_distance', 'target_right', 'target_left')}
BEARING_PAIR_FULL_DEG = 90.0     # a bearing this far off the heading fires its side at the top rate

# Group frequencies in Hz, indexed by interval: (ultrasonic, target distance, target angle).
FREQUENCY_TABLES_HZ = {
    'reference': ((0.0, 20.0, 40.0), (10.0, 20.0, 30.0, 40.0), (10.0, 20.0, 30.0, 40.0)),
    'proposed': ((0.0, 50.0, 100.0), (25.0, 50.0, 75.0, 100.0), (25.0, 50.0, 75.0, 100.0)),
}


def input_groups(network_cfg):
    """The names of the input groups, in neuron order: the beams right to left, then
    the target's groups."""
    return (('us_right', 'us_right_diag') + FRONT_GROUPS[network_cfg.front_code] +
            ('us_left_diag', 'us_left') + TARGET_GROUPS[network_cfg.target_code])


def ultrasonic_intervals(ranges_px):
    """Each beam's interval (0..2): what the network sees of a range."""
    return np.searchsorted(ULTRASONIC_EDGES_PX, ranges_px, side='right')


def reading_side(ranges_px):
    """'right' or 'left': the side of the nearest beam (model.md section 5.2 Choice); the
    front beam counts for the side whose diagonal reads closer; ties go right (the
    rightmost nearest beam, the right diagonal)."""
    nearest = int(np.argmin(ranges_px))
    if nearest in RIGHT_BEAMS:
        return 'right'
    if nearest in LEFT_BEAMS:
        return 'left'
    return 'right' if ranges_px[RIGHT_BEAMS[1]] <= ranges_px[LEFT_BEAMS[0]] else 'left'


def interval_side(seen):
    """'right' or 'left': the side of an obstacle as the network sees it, from the five
    beams' intervals: the side whose nearest beam is in the nearer interval, else the
    side of the nearer diagonal, else the right (model.md section 10.2); the front
    beam, on neither side, never decides."""
    right, left = min(seen[b] for b in RIGHT_BEAMS), min(seen[b] for b in LEFT_BEAMS)
    if right == left:
        right, left = seen[RIGHT_BEAMS[1]], seen[LEFT_BEAMS[0]]
    return 'left' if left < right else 'right'


def intervals(observation: Observation):
    """The seven interval indices: five ultrasonic (0..2), distance (0..3), region (0..3).

    Each reading's interval is the count of edges at or below it, as
    ultrasonic_intervals finds it, here on plain floats (px in float64, as ranges_px
    converts): every control step encodes once, and numpy's per-call cost was most of it.
    """
    ultrasonic = tuple(bisect.bisect_right(ULTRASONIC_EDGES_PX, range_m * PX_PER_M)
                       for range_m in observation.ranges_m.tolist())
    distance = bisect.bisect_right(TARGET_DISTANCE_EDGES_PX, observation.target_distance_px)
    return ultrasonic + (distance, observation.target_region - 1)


def group_frequencies_hz(observation: Observation, network_cfg):
    """Firing rate of each input group (input_groups order) for `network_cfg`'s table
    and codes."""
    ultrasonic_hz, distance_hz, region_hz = FREQUENCY_TABLES_HZ[network_cfg.frequency_table]
    index = intervals(observation)
    ranges_px = observation.ranges_px        # converted once: graded, the side and the share
    if network_cfg.ultrasonic_code == 'graded':
        rates = list(graded_hz(ranges_px, ultrasonic_hz[-1]))
    else:
        if network_cfg.ultrasonic_code == 'proximity':
            ultrasonic_hz = ultrasonic_hz[::-1]
        rates = [ultrasonic_hz[i] for i in index[:5]]
    if network_cfg.front_code == 'sided':
        front = rates[FRONT_BEAM]
        pair = (front, 0.0) if seen_side(ranges_px, index[:5], network_cfg) == 'right' \
            else (0.0, front)
        rates[FRONT_BEAM:FRONT_BEAM + 1] = pair
    rates.append(distance_hz[index[5]])
    if network_cfg.target_code == 'region_rate':
        side_hz = [region_hz[index[6]]]
    else:
        side_hz = list(bearing_pair_hz(observation.target_bearing_rad, region_hz[-1]))
    rates.extend(np.asarray(side_hz) * target_share(ranges_px, index[:5],
                                                    network_cfg.target_near_obstacle,
                                                    observation.target_distance_px))
    return np.asarray(rates, dtype=np.float64)


def graded_hz(ranges_px, top_hz):
    """Each beam's rate under the graded code: top_hz at contact, falling linearly to 0
    at the far interval's start (ULTRASONIC_EDGES_PX[-1], 200 px) and beyond; at the
    interval edges (0, 100, 200 px) the proximity code's rates."""
    far_px = ULTRASONIC_EDGES_PX[-1]
    return top_hz * np.clip(1.0 - np.asarray(ranges_px, dtype=np.float64) / far_px, 0.0, 1.0)


def seen_side(ranges_px, seen, network_cfg):
    """The side of an obstacle as the network sees it: by its readings under the graded
    code (reading_side), by the beams' intervals otherwise (interval_side)."""
    if network_cfg.ultrasonic_code == 'graded':
        return reading_side(ranges_px)
    return interval_side(seen)


def target_share(ranges_px, seen, near_obstacle, target_distance_px):
    """The share of their rate at which the target's side groups fire
    (NetworkConfig.target_near_obstacle): 1 ('fire'); 0 while a beam is in its nearest
    interval, else 1 ('silent'); the nearest reading over that interval's edge, at most
    1 ('fade'); over the lesser of that edge and the target's distance
    ('fade_beyond_target')."""
    if near_obstacle == 'fire':
        return 1.0
    if near_obstacle == 'silent':
        return 0.0 if min(seen) == 0 else 1.0
    edge_px = ULTRASONIC_EDGES_PX[0]
    if near_obstacle == 'fade_beyond_target':
        edge_px = min(edge_px, max(float(target_distance_px), 1.0))
    return min(1.0, float(np.min(ranges_px)) / edge_px)


def bearing_pair_hz(bearing_rad, top_hz):
    """(target on the right, target on the left) rates: the side of the bearing fires at
    top_hz times min(|bearing|, 90 deg) / 90 deg, the other is silent."""
    bearing_deg = math.degrees(float(bearing_rad))
    rate = top_hz * min(abs(bearing_deg), BEARING_PAIR_FULL_DEG) / BEARING_PAIR_FULL_DEG
    return (rate, 0.0) if bearing_deg < 0 else (0.0, rate)


STATE_SHAPE = (N_ULTRASONIC_INTERVALS,) * 5 + (N_DISTANCE_INTERVALS, N_REGIONS)
N_STATES = math.prod(STATE_SHAPE)


def state_index(observation: Observation):
    """A single integer in 0..3887 for the tabular baseline: the intervals in row-major
    order over STATE_SHAPE (np.ravel_multi_index's)."""
    index = 0
    for interval, size in zip(intervals(observation), STATE_SHAPE):
        index = index * size + interval
    return index

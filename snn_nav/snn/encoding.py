"""Readings -> intervals -> group frequencies (model.md section 2), in one place.

The interval indices are also the discretised state of the Q-learning baseline
(3^5 x 4 x 4 = 3,888 states).
"""
import numpy as np

from sim_node.observation import Observation, TARGET_RANGE_PX

ULTRASONIC_EDGES_PX = (100.0, 200.0)          # 0-99, 100-199, 200-300 px
TARGET_DISTANCE_EDGES_PX = tuple(TARGET_RANGE_PX * k / 4 for k in (1, 2, 3))
N_ULTRASONIC_INTERVALS = 3
N_DISTANCE_INTERVALS = 4
N_REGIONS = 4
N_INPUT_GROUPS = 7

# Group frequencies in Hz, indexed by interval: (ultrasonic, target distance, target angle).
FREQUENCY_TABLES_HZ = {
    'reference': ((0.0, 20.0, 40.0), (10.0, 20.0, 30.0, 40.0), (10.0, 20.0, 30.0, 40.0)),
    'proposed': ((0.0, 50.0, 100.0), (25.0, 50.0, 75.0, 100.0), (25.0, 50.0, 75.0, 100.0)),
}


def intervals(observation: Observation):
    """The seven interval indices: five ultrasonic (0..2), distance (0..3), region (0..3)."""
    ultrasonic = np.searchsorted(ULTRASONIC_EDGES_PX, observation.ranges_px, side='right')
    distance = int(np.searchsorted(TARGET_DISTANCE_EDGES_PX, observation.target_distance_px,
                                   side='right'))
    return tuple(int(u) for u in ultrasonic) + (distance, observation.target_region - 1)


def group_frequencies_hz(observation: Observation, table='proposed'):
    """Firing rate of each of the seven input groups, in the order of the readings."""
    ultrasonic_hz, distance_hz, region_hz = FREQUENCY_TABLES_HZ[table]
    index = intervals(observation)
    rates = [ultrasonic_hz[i] for i in index[:5]] + [distance_hz[index[5]], region_hz[index[6]]]
    return np.asarray(rates, dtype=np.float64)


def state_index(observation: Observation):
    """A single integer in 0..3887 for the tabular baseline."""
    shape = (N_ULTRASONIC_INTERVALS,) * 5 + (N_DISTANCE_INTERVALS, N_REGIONS)
    return int(np.ravel_multi_index(intervals(observation), shape))


N_STATES = N_ULTRASONIC_INTERVALS ** 5 * N_DISTANCE_INTERVALS * N_REGIONS

"""Topic names and message <-> core conversions: the ROS wire format, without rclpy.

Every node builds and reads messages only through this module (re-exported with the
QoS profiles by `snn_nav.nodes.messages`), and analysis reads bags through it, so the
wire format (SI units, REP 103 signs, float32 readings) is written once. Only the
generated message classes are imported, which load no rclpy. An Observation rebuilt
from the three sensor messages is bit-identical to the one the world produced, which
is what makes a ROS run and an in-process run follow the same trajectory.
"""
import array
import functools
import math
from typing import NamedTuple

import numpy as np
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan, Range
from std_msgs.msg import (Float32MultiArray, Float64MultiArray, MultiArrayDimension,
                             MultiArrayLayout, String)

from sim_node.observation import (PX_PER_M, TARGET_RANGE_PX, ULTRASONIC_BEARINGS_DEG,
                                  ULTRASONIC_RANGE_PX, Observation)
from snn_nav.rewards import GROUP_NAMES, OUTCOMES
from snn_nav.scan_sectors import reduce_scan

ULTRASONIC = '/ultrasonic'
TARGET_DISTANCE = '/target/distance'
TARGET_ANGLE = '/target/angle'
ODOM = '/odom'
CLOCK = '/clock'
TRIAL_OUTCOME = '/trial/outcome'
TRIAL_STATE = '/trial/state'
SCENARIO_MAP = '/scenario/map'
REWARD = '/reward'
CMD_VEL = '/cmd_vel'
MOTOR_RATES = '/snn/motor_rates'
SPIKE_COUNTS = '/snn/spike_counts'
RESET_SERVICE = '/sim/reset'

SIM_NODE = 'sim'
ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'

_BEAM_STEP_RAD = math.radians(ULTRASONIC_BEARINGS_DEG[1] - ULTRASONIC_BEARINGS_DEG[0])
ULTRASONIC_RANGE_M = np.float32(ULTRASONIC_RANGE_PX / PX_PER_M)
TARGET_RANGE_M = TARGET_RANGE_PX / PX_PER_M
OUTCOME_LEVELS = {'running': DiagnosticStatus.OK, 'arrival': DiagnosticStatus.OK,
                  'timeout': DiagnosticStatus.WARN, 'collision': DiagnosticStatus.ERROR}


# --- time -----------------------------------------------------------------------------
def time_msg(stamp_ns):
    return Time(sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000))


def stamp_ns(stamp):
    """Nanoseconds of a builtin_interfaces/Time (a header's stamp)."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def period_ns(period_s):
    """One control period in whole nanoseconds; step k is stamped k * period_ns."""
    if not (math.isfinite(period_s) and period_s > 0):
        raise ValueError(f'control_period_s must be a positive number, got {period_s}')
    return round(period_s * 1e9)


# --- observation ----------------------------------------------------------------------
def scan_message(ranges_m, stamp_ns_):
    """The 5-beam LaserScan, right to left; no echo within 3 m is +inf (REP 117)."""
    ranges = np.asarray(ranges_m, dtype=np.float32)
    msg = LaserScan()
    msg.header.stamp = time_msg(stamp_ns_)
    msg.header.frame_id = BASE_FRAME
    msg.angle_min = math.radians(ULTRASONIC_BEARINGS_DEG[0])
    msg.angle_max = math.radians(ULTRASONIC_BEARINGS_DEG[-1])
    msg.angle_increment = _BEAM_STEP_RAD
    msg.range_min = 0.0
    msg.range_max = float(ULTRASONIC_RANGE_M)
    no_echo_as_inf = np.where(ranges < ULTRASONIC_RANGE_M, ranges, np.float32(np.inf))
    msg.ranges = array.array('f', no_echo_as_inf.astype(np.float32).tobytes())
    return msg


def distance_message(distance_m, stamp_ns_):
    """Distance to the target, a Range of an omnidirectional sensor (0..8 m)."""
    msg = Range()
    msg.header.stamp = time_msg(stamp_ns_)
    msg.header.frame_id = BASE_FRAME
    msg.radiation_type = Range.ULTRASOUND
    msg.field_of_view = 2.0 * math.pi
    msg.min_range = 0.0
    msg.max_range = TARGET_RANGE_M
    msg.range = float(distance_m)
    return msg


def angle_message(bearing_rad, stamp_ns_):
    """Bearing of the target as a rotation vector about +z (counter-clockwise positive)."""
    msg = Vector3Stamped()
    msg.header.stamp = time_msg(stamp_ns_)
    msg.header.frame_id = BASE_FRAME
    msg.vector.z = float(bearing_rad)
    return msg


def observation_messages(obs, stamp_ns_):
    """(LaserScan, Range, Vector3Stamped) carrying `obs`, all stamped stamp_ns_."""
    return (scan_message(obs.ranges_m, stamp_ns_),
            distance_message(obs.target_distance_m, stamp_ns_),
            angle_message(obs.target_bearing_rad, stamp_ns_))


def observation_from_messages(scan, distance, angle):
    """The Observation of one step; the scan may have any beam count (scan_sectors)."""
    ranges_m = reduce_scan(scan.ranges, scan.angle_min, scan.angle_increment,
                           scan.range_min, scan.range_max)
    return Observation(ranges_m, np.float32(distance.range), np.float32(angle.vector.z))


# --- steering -------------------------------------------------------------------------
def angular_z_from_theta(theta_deg, period_s):
    """REP 103 yaw rate of a steering angle: theta > 0 turns right, so z < 0."""
    return -math.radians(theta_deg) / period_s


def twist_from_theta(theta_deg, speed_m_s, period_s):
    msg = Twist()
    msg.linear.x = float(speed_m_s)
    msg.angular.z = angular_z_from_theta(float(theta_deg), period_s)
    return msg


def theta_from_angular_z(angular_z, period_s):
    """The steering angle (degrees) of a yaw rate: the exact inverse of angular_z_from_theta.

    -degrees(z * period) can be an ulp off the theta that produced z, so the float
    that maps back onto z exactly is chosen among its neighbours (the shortest one
    where several do): the world then moves bit for bit as it does in one process.
    Two neighbouring floats can share one z, so this is exact for every theta of at
    most 15 significant digits (what SNN rates and Q actions give) and at most 1 ulp
    off otherwise.
    """
    estimate = -math.degrees(float(angular_z) * period_s)
    candidates = [estimate]
    for direction in (math.inf, -math.inf):
        value = estimate
        for _ in range(4):
            value = math.nextafter(value, direction)
            candidates.append(value)
    exact = [theta for theta in candidates if angular_z_from_theta(theta, period_s) == angular_z]
    return min(exact, key=lambda theta: len(repr(theta))) if exact else estimate


def odom_message(pose_px, theta_deg, speed_m_s, period_s, stamp_ns_):
    """Pose in metres (odom frame = scenario frame) and the motion that led to it."""
    x_px, y_px, heading_rad = pose_px
    msg = Odometry()
    msg.header.stamp = time_msg(stamp_ns_)
    msg.header.frame_id = ODOM_FRAME
    msg.child_frame_id = BASE_FRAME
    msg.pose.pose.position.x = x_px / PX_PER_M
    msg.pose.pose.position.y = y_px / PX_PER_M
    msg.pose.pose.orientation.z = math.sin(heading_rad / 2.0)
    msg.pose.pose.orientation.w = math.cos(heading_rad / 2.0)
    msg.twist.twist.linear.x = float(speed_m_s)
    msg.twist.twist.angular.z = angular_z_from_theta(float(theta_deg), period_s)
    return msg


def position_px(odom):
    """(x_px, y_px) of an Odometry message."""
    position = odom.pose.pose.position
    return position.x * PX_PER_M, position.y * PX_PER_M


# --- trial events and state -----------------------------------------------------------
class TrialEvent(NamedTuple):
    """Where step k stands: which trial (from 1), its step count, its outcome."""
    trial: int
    step: int
    outcome: str


def trial_event_message(event, stamp_ns_):
    """A stamped diagnostic status: message = outcome, values trial and step."""
    if event.outcome not in OUTCOMES:
        raise ValueError(f'outcome must be one of {OUTCOMES}, got {event.outcome!r}')
    msg = DiagnosticArray()
    msg.header.stamp = time_msg(stamp_ns_)
    msg.status = [DiagnosticStatus(
        level=OUTCOME_LEVELS[event.outcome], name='trial', message=event.outcome,
        hardware_id=SIM_NODE,
        values=[KeyValue(key='trial', value=str(event.trial)),
                KeyValue(key='step', value=str(event.step))])]
    return msg


def trial_event_from_message(msg):
    status = msg.status[0]
    values = {pair.key: pair.value for pair in status.values}
    return TrialEvent(int(values['trial']), int(values['step']), status.message)


# The stamped messages that make one control step, matched by stamp: (part, type, topic).
STEP_PARTS = (('scan', LaserScan, ULTRASONIC), ('distance', Range, TARGET_DISTANCE),
              ('angle', Vector3Stamped, TARGET_ANGLE), ('event', DiagnosticArray, TRIAL_OUTCOME))


def step_from_parts(parts):
    """The step's (Observation, TrialEvent) from its STEP_PARTS messages, by part name."""
    return (observation_from_messages(parts['scan'], parts['distance'], parts['angle']),
            trial_event_from_message(parts['event']))


def trial_state_message(phase, trial, trials, movement_threshold_deg=None):
    """The conductor's latched state, e.g. '{phase: learning, trial: 3, trials: 20,
    movement_threshold_deg: 1.0}': what a bag needs to count N_mv as the run did.

    Without a threshold the field is left out, as conductors before it wrote the state.
    """
    state = {'phase': phase, 'trial': int(trial), 'trials': int(trials)}
    if movement_threshold_deg is not None:
        state['movement_threshold_deg'] = float(movement_threshold_deg)
    text = yaml.safe_dump(state, default_flow_style=True, sort_keys=False, width=math.inf)
    return String(data=text.strip())


def trial_state_from_message(msg):
    return yaml.safe_load(msg.data)


# --- labelled arrays ------------------------------------------------------------------
def labelled_array(values, labels, message_type=Float32MultiArray):
    """A *MultiArray whose dim[i].label names data[i] (echo it and read it)."""
    values = np.asarray(values, dtype=np.float64).ravel()
    if values.size != len(labels):
        raise ValueError(f'{values.size} values for {len(labels)} labels {list(labels)}')
    msg = message_type()
    msg.layout = _layout(tuple(labels))
    msg.data = values.tolist()
    return msg


@functools.lru_cache(maxsize=16)
def _layout(labels):
    """One layout per label set (built once: messages are serialized at publish)."""
    return MultiArrayLayout(dim=[MultiArrayDimension(label=label, size=1, stride=1)
                                 for label in labels])


def array_from_labelled(msg, labels):
    """The values of a labelled array, checking its labels are exactly `labels`."""
    got = tuple(dim.label for dim in msg.layout.dim)
    if got != tuple(labels):
        raise ValueError(f'array labels {got} are not the expected {tuple(labels)}')
    return np.asarray(msg.data, dtype=np.float64)


def reward_message(group_rewards):
    """Float64, not Float32: the SNN learns from exactly the reward the core computed."""
    return labelled_array(group_rewards, GROUP_NAMES, Float64MultiArray)


def rewards_from_message(msg):
    """The 12 group rewards of a /reward message."""
    return array_from_labelled(msg, GROUP_NAMES)

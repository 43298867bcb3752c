"""Topic names and message <-> core conversions: the ROS wire format, without rclpy.

Every node builds and reads messages only through this module (re-exported with the
QoS profiles by `snn_nav.nodes.messages`), and analysis reads bags through it, so the
wire format (SI units, REP 103 signs, float32 readings) is written once. Builders
make message objects (rclpy serializes them at publish); readers (`*_from_cdr`) take
the serialized CDR bytes, which is what a raw subscription delivers and what a bag
stores, and read only the fields the core needs (`cdr`): microseconds, where
rclpy's conversion to message objects costs tens. Only the generated message
classes are imported, which load no rclpy. An Observation rebuilt from the three
sensor messages is bit-identical to the one the world produced, which is what makes
a ROS run and an in-process run follow the same trajectory.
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
from snn_nav.cdr import CdrReader, leading_stamp_ns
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


def scan_sectors_from_cdr(data, topic=ULTRASONIC):
    """The five sector ranges of a serialized LaserScan of any beam count (scan_sectors)."""
    reader = CdrReader(data, f'sensor_msgs/LaserScan on {topic}')
    reader.header()
    angle_min_rad, _, angle_increment_rad, _, _, range_min_m, range_max_m = reader.float32s(
        7, 'angle_min..range_max')
    ranges_m = reader.float32_sequence('ranges')
    reader.skip_sequence(4, 'intensities')
    return reduce_scan(ranges_m, angle_min_rad, angle_increment_rad, range_min_m, range_max_m)


def distance_from_cdr(data, topic=TARGET_DISTANCE):
    """The float32 range of a serialized sensor_msgs/Range."""
    reader = CdrReader(data, f'sensor_msgs/Range on {topic}')
    reader.header()
    reader.uint8('radiation_type')
    _, _, _, distance_m, _ = reader.float32s(5, 'field_of_view..variance')
    return np.float32(distance_m)


def bearing_from_cdr(data, topic=TARGET_ANGLE):
    """The bearing (vector.z, as float32) of a serialized geometry_msgs/Vector3Stamped."""
    reader = CdrReader(data, f'geometry_msgs/Vector3Stamped on {topic}')
    reader.header()
    _, _, z = reader.float64s(3, 'vector')
    return np.float32(z)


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


class OdomReading(NamedTuple):
    """What trial rebuilding needs of one /odom: where the robot is, how it got there."""
    position_px: tuple          # (x_px, y_px)
    angular_z: float            # twist.twist.angular.z (rad/s), REP 103


def odometry_from_cdr(data, topic=ODOM):
    """The OdomReading of a serialized nav_msgs/Odometry."""
    reader = CdrReader(data, f'nav_msgs/Odometry on {topic}')
    reader.header()
    reader.string('child_frame_id')
    x_m, y_m, _ = reader.float64s(3, 'pose.pose.position')
    reader.skip(4 + 36 + 3, 8, 'pose.pose.orientation, pose.covariance, twist.twist.linear')
    _, _, angular_z = reader.float64s(3, 'twist.twist.angular')
    reader.skip(36, 8, 'twist.covariance')
    return OdomReading((x_m * PX_PER_M, y_m * PX_PER_M), angular_z)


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


def trial_event_from_cdr(data, topic=TRIAL_OUTCOME):
    """The TrialEvent of a serialized DiagnosticArray (its first status)."""
    what = f'diagnostic_msgs/DiagnosticArray on {topic}'
    reader = CdrReader(data, what)
    reader.header()
    if reader.count('status') == 0:
        raise ValueError(f'{what}: no status (the trial event is status[0])')
    reader.uint8('status[0].level')
    reader.string('status[0].name')
    outcome = reader.string('status[0].message')
    reader.string('status[0].hardware_id')
    values = {}
    for _ in range(reader.count('status[0].values')):
        key = reader.string('status[0].values[].key')
        values[key] = reader.string('status[0].values[].value')
    if outcome not in OUTCOMES:
        raise ValueError(f'{what}: outcome {outcome!r} is not one of {OUTCOMES}')
    try:
        return TrialEvent(int(values['trial']), int(values['step']), outcome)
    except (KeyError, ValueError):
        raise ValueError(f'{what}: values {values} lack integer "trial" and "step"') from None


class StepPart(NamedTuple):
    """One stamped message of a control step: its part name, type, topic and reader."""
    part: str
    message_type: type
    topic: str
    read: object                # serialized CDR -> the part's value

    def stamp_ns(self, data):
        return leading_stamp_ns(data, f'{self.message_type.__name__} on {self.topic}')


# The stamped messages that make one control step, matched by stamp. Each is read as it
# comes, so only the last one's reading is left between the step's arrival and the act.
STEP_PARTS = (StepPart('scan', LaserScan, ULTRASONIC, scan_sectors_from_cdr),
              StepPart('distance', Range, TARGET_DISTANCE, distance_from_cdr),
              StepPart('angle', Vector3Stamped, TARGET_ANGLE, bearing_from_cdr),
              StepPart('event', DiagnosticArray, TRIAL_OUTCOME, trial_event_from_cdr))


# What trial rebuilding reads of each step (the conductor live, analysis from a bag).
TRIAL_RECORD_PARTS = (StepPart('odom', Odometry, ODOM, odometry_from_cdr), STEP_PARTS[-1])


def step_from_parts(parts):
    """The step's (Observation, TrialEvent) from its STEP_PARTS' values, by part name."""
    return Observation(parts['scan'], parts['distance'], parts['angle']), parts['event']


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


def text_from_cdr(data, topic):
    """The text of a serialized std_msgs/String."""
    return CdrReader(data, f'std_msgs/String on {topic}').string('data')


def trial_state_from_cdr(data, topic=TRIAL_STATE):
    """The conductor's state dict of a serialized /trial/state."""
    return yaml.safe_load(text_from_cdr(data, topic))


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


_ARRAY_DATA = {Float32MultiArray: CdrReader.float32_sequence,
               Float64MultiArray: CdrReader.float64_sequence}


def labelled_array_from_cdr(data, labels, topic, message_type=Float32MultiArray):
    """The values (float64) of a serialized labelled *MultiArray, checking that its
    labels are exactly `labels`, one value each."""
    what = f'std_msgs/{message_type.__name__} on {topic}'
    reader = CdrReader(data, what)
    got = []
    for _ in range(reader.count('layout.dim')):
        got.append(reader.string('layout.dim[].label'))
        reader.skip(2, 4, 'layout.dim[].size, stride')
    if tuple(got) != tuple(labels):
        raise ValueError(f'{what}: array labels {tuple(got)} are not the expected '
                         f'{tuple(labels)}')
    reader.uint32('layout.data_offset')
    values = _ARRAY_DATA[message_type](reader, 'data').astype(np.float64)
    if values.size != len(labels):
        raise ValueError(f'{what}: {values.size} values for {len(labels)} labels')
    return values


def reward_message(group_rewards):
    """Float64, not Float32: the SNN learns from exactly the reward the core computed."""
    return labelled_array(group_rewards, GROUP_NAMES, Float64MultiArray)


def rewards_from_cdr(data):
    """The 12 group rewards of a serialized /reward message."""
    return labelled_array_from_cdr(data, GROUP_NAMES, REWARD, Float64MultiArray)

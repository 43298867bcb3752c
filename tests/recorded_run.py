"""A hand-made bag of a tiny run, written as recorder_node writes one (no ROS graph).

Scenario 1, 1 s per step, 15 px per step along +x from (100, 300):
- trial 1 (learning): steering 0, 5, -0.5 deg, collision at step 3; step 1 is
  republished twice (the sim does so while it waits for a command);
- trial 2 (testing): steering 20, -20 deg, arrival at step 2;
- trial 3 (testing) starts but has not ended when the recording stops.
With the 1 deg movement threshold (on /trial/state, as the conductor writes it): trial 1
has 1 steering movement, trial 2 has 2.
"""
from importlib import resources

from snn_nav.bags.writer import BagWriter, offered_qos
from snn_nav.snn.rewards import GROUP_NAMES, MOTORS
from snn_nav.wire import messages as m
from snn_nav.bags.message_time import MessageClock

PERIOD_S = 1.0
SPEED_M_S = 0.15
START_PX = (100.0, 300.0)
# (phase, [(theta_deg applied to reach this step, outcome)], republished step indexes)
TRIALS = [
    ('learning', [(0.0, 'running'), (0.0, 'running'), (5.0, 'running'),
                  (-0.5, 'collision')], (1, 1)),
    ('testing', [(0.0, 'running'), (20.0, 'running'), (-20.0, 'arrival')], ()),
    ('testing', [(0.0, 'running')], ()),
]
EXPECTED_TRIALS = [
    {'phase': 'learning', 'outcome': 'collision', 'steps': 3, 'steering_moves': 1,
     'path': [[100.0, 300.0], [115.0, 300.0], [130.0, 300.0], [145.0, 300.0]]},
    {'phase': 'testing', 'outcome': 'arrival', 'steps': 2, 'steering_moves': 2,
     'path': [[100.0, 300.0], [115.0, 300.0], [130.0, 300.0]]},
]
TOPIC_TYPES = {
    m.SCENARIO_MAP: 'std_msgs/msg/String', m.TRIAL_STATE: 'std_msgs/msg/String',
    m.ODOM: 'nav_msgs/msg/Odometry', m.TRIAL_OUTCOME: 'diagnostic_msgs/msg/DiagnosticArray',
    m.REWARD: 'std_msgs/msg/Float64MultiArray', m.MOTOR_RATES: 'std_msgs/msg/Float32MultiArray',
}
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
SCAN_TYPE = 'sensor_msgs/msg/LaserScan'
RANGES_M = (0.5, 3.0, 1.25, 3.0, 2.0)           # every step's scan: beams 2 and 4 see nothing
LATCHED = (m.SCENARIO_MAP, m.TRIAL_STATE)


def reward_of(stamp_index):
    """A distinct, exactly representable reward vector per step."""
    return [0.25 * stamp_index + 0.125 * group for group in range(len(GROUP_NAMES))]


def write_run_bag(path, with_clock=False, movement_threshold_deg=1.0, with_scans=False,
                  namespace=''):
    """The run above as a bag at `path`; returns the number of messages written.

    movement_threshold_deg=None writes /trial/state without it, as conductors once did;
    with_scans adds each step's /ultrasonic (RANGES_M); namespace: the session's
    (/NS/odom, ...; '' for the root).
    """
    clock = MessageClock()
    with BagWriter(path) as bag:
        def add(topic, type_name, qos):
            bag.add_topic(m.full_name(namespace, topic), type_name, [qos])

        for topic, type_name in TOPIC_TYPES.items():
            add(topic, type_name, offered_qos(depth=1, durability='transient_local')
                if topic in LATCHED else offered_qos(history='keep_all'))
        if with_clock:
            add(m.CLOCK, CLOCK_TYPE, offered_qos())
        if with_scans:
            add(m.ULTRASONIC, SCAN_TYPE, offered_qos(history='keep_all'))

        def write(topic, data):
            topic = m.full_name(namespace, topic)
            bag.write(topic, data, clock.time_ns(bag.topics[topic], data))

        text = (resources.files('sim_node') / 'scenarios' / 'scenario1.yaml').read_text()
        write(m.SCENARIO_MAP, m.text_cdr(text))
        stamp_index = 0
        for trial, (phase, steps, republished) in enumerate(TRIALS, start=1):
            write(m.TRIAL_STATE, m.trial_state_cdr(phase, trial, len(TRIALS),
                                                   movement_threshold_deg))
            for step, (theta_deg, outcome) in enumerate(steps):
                stamp_ns = stamp_index * m.period_ns(PERIOD_S)
                pose = (START_PX[0] + 15.0 * step, START_PX[1], 0.0)
                odom = m.odom_cdr(pose, theta_deg, SPEED_M_S, PERIOD_S, stamp_ns)
                event = m.trial_event_cdr(m.TrialEvent(trial, step, outcome), stamp_ns)
                for _ in range(1 + republished.count(step)):
                    if with_clock:
                        write(m.CLOCK, m.clock_cdr(stamp_ns))
                    write(m.ODOM, odom)
                    write(m.TRIAL_OUTCOME, event)
                    if with_scans:
                        write(m.ULTRASONIC, m.scan_cdr(RANGES_M, stamp_ns))
                write(m.REWARD, m.reward_cdr(reward_of(stamp_index)))
                write(m.MOTOR_RATES, m.labelled_array_cdr([10.0 + stamp_index, 20.0], MOTORS))
                stamp_index += 1
        return bag.message_count

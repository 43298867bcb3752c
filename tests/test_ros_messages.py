"""The ROS wire format: conversions are exact, labelled, and lockstep matching is by stamp.

No DDS here: messages are built and read back in process.
"""
import math

import numpy as np
import pytest
import yaml
from hypothesis import given, strategies as st

from sim_node.observation import Observation
from snn_nav.lockstep import RewardPipeline, StepAssembler
from snn_nav.nodes import messages as m
from snn_nav.rewards import GROUP_NAMES

ranges_m = st.lists(st.floats(0.0, 3.0, width=32), min_size=5, max_size=5)


@given(ranges_m, st.floats(0.0, 8.0, width=32), st.floats(-3.0, 3.0, width=32),
       st.integers(0, 10**12))
def test_observation_survives_its_messages_bit_for_bit(ranges, distance, bearing, stamp):
    obs = Observation(ranges, distance, bearing)
    scan, dist, angle = m.observation_messages(obs, stamp)
    assert {m.stamp_ns(msg.header.stamp) for msg in (scan, dist, angle)} == {stamp}
    back = m.observation_from_messages(scan, dist, angle)
    assert back.ranges_m.tobytes() == obs.ranges_m.tobytes()
    assert back.target_distance_m.tobytes() == obs.target_distance_m.tobytes()
    assert back.target_bearing_rad.tobytes() == obs.target_bearing_rad.tobytes()


def test_scan_layout_is_rep103_and_no_echo_is_inf():
    scan = m.scan_message([0.5, 3.0, 1.0, 2.999, 3.0], 0)
    assert (scan.angle_min, scan.angle_max) == (-math.pi / 2, math.pi / 2)
    assert scan.angle_min + 4 * scan.angle_increment == pytest.approx(scan.angle_max)
    assert scan.range_max == 3.0
    assert scan.ranges[0] == np.float32(0.5) and math.isinf(scan.ranges[1])
    assert math.isinf(scan.ranges[4]) and scan.ranges[3] == np.float32(2.999)


@given(st.integers(-180_000_000, 180_000_000).map(lambda i: i / 1e6),
       st.sampled_from([1.0, 0.5, 0.1, 0.3, 2.0]))
def test_theta_of_up_to_15_digits_survives_twist_exactly(theta_deg, period_s):
    twist = m.twist_from_theta(theta_deg, 0.15, period_s)
    assert m.theta_from_angular_z(twist.angular.z, period_s) == theta_deg


@given(st.floats(-180.0, 180.0).filter(lambda t: t == 0.0 or abs(t) > 1e-300),
       st.sampled_from([1.0, 0.1, 0.3]))
def test_any_theta_survives_twist_within_an_ulp(theta_deg, period_s):
    back = m.theta_from_angular_z(m.angular_z_from_theta(theta_deg, period_s), period_s)
    assert abs(back - theta_deg) <= math.ulp(theta_deg)


def test_positive_theta_turns_right_so_angular_z_is_negative():
    twist = m.twist_from_theta(30.0, 0.15, 1.0)
    assert twist.angular.z == pytest.approx(-math.radians(30.0))
    assert twist.linear.x == 0.15


def test_odometry_pose_in_metres_and_yaw_quaternion():
    odom = m.odom_message((250.0, 120.0, math.pi / 2), -10.0, 0.15, 1.0, 5)
    assert m.position_px(odom) == pytest.approx((250.0, 120.0))
    q = odom.pose.pose.orientation
    assert 2 * math.atan2(q.z, q.w) == pytest.approx(math.pi / 2)
    assert odom.twist.twist.angular.z == pytest.approx(math.radians(10.0))


def test_trial_event_round_trip_and_levels():
    event = m.TrialEvent(trial=3, step=57, outcome='collision')
    msg = m.trial_event_message(event, 123)
    assert m.trial_event_from_message(msg) == event
    assert msg.status[0].level == msg.status[0].ERROR
    with pytest.raises(ValueError, match='outcome must be one of'):
        m.trial_event_message(m.TrialEvent(1, 0, 'crashed'), 0)


def test_reward_message_names_every_group_and_keeps_float64():
    values = np.arange(12) / 7.0
    msg = m.reward_message(values)
    assert [dim.label for dim in msg.layout.dim] == list(GROUP_NAMES)
    assert np.array_equal(m.rewards_from_message(msg), values)
    mislabelled = m.labelled_array(values, ('left/other',) + GROUP_NAMES[1:])
    with pytest.raises(ValueError, match='labels'):
        m.rewards_from_message(mislabelled)


def test_launcher_starts_the_first_trial_as_the_protocol_needs():
    from snn_nav.launch import build_parser, first_trial_settings, ros_value, stack_commands
    assert first_trial_settings('S4', '2', None, None) == ('alternate', True)
    assert first_trial_settings('S4', '2', 0, 3) == ('random', False)
    assert ros_value('1') == "'1'" and ros_value(True) == 'true' and ros_value(0.5) == '0.5'
    q = stack_commands(build_parser().parse_args(['--method', 'Q', '--scenario', '1']))
    s4 = stack_commands(build_parser().parse_args(['--method', 'S4', '--scenario', '1',
                                                   '--record', 'x.mcap']))
    assert sorted(q) == ['conductor', 'qlearning', 'sim']
    assert sorted(s4) == ['conductor', 'recorder', 'reward', 'sim', 'snn_controller']
    assert "scenario:='1'" in s4['sim'] and 'paused:=true' in s4['sim']


def test_trial_state_is_readable_yaml():
    msg = m.trial_state_message('testing', 4, 20)
    assert msg.data == '{phase: testing, trial: 4, trials: 20}'
    assert m.trial_state_from_message(msg) == {'phase': 'testing', 'trial': 4, 'trials': 20}
    msg = m.trial_state_message('learning', 3, 20, 0.1)
    assert msg.data == '{phase: learning, trial: 3, trials: 20, movement_threshold_deg: 0.1}'
    assert m.trial_state_from_message(msg)['movement_threshold_deg'] == 0.1


def test_period_ns_rejects_nonsense():
    assert m.period_ns(0.5) == 500_000_000
    with pytest.raises(ValueError, match='control_period_s'):
        m.period_ns(0.0)


# --- lockstep matching ------------------------------------------------------------------
def test_steps_complete_by_stamp_whatever_the_arrival_order():
    steps = StepAssembler(('scan', 'event'))
    assert steps.add('event', 'e1', 1) == []
    assert steps.add('scan', 's1', 1) == [(1, {'scan': 's1', 'event': 'e1'})]


def test_republished_copies_are_delivered_once():
    steps = StepAssembler(('scan', 'event'))
    steps.add('scan', 's1', 1)
    steps.add('event', 'e1', 1)
    assert steps.add('scan', 's1 again', 1) == []
    assert steps.add('event', 'e1 again', 1) == []
    assert steps.add('scan', 's2', 2) == []


def test_reward_pipeline_acts_at_once_and_learns_before_the_next_step():
    work = RewardPipeline()
    assert work.add_step('s1', running=True) == []                    # reward node not up
    assert work.add_reward('r1') == [('act', 's1'), ('learn', 'r1')]
    assert work.add_step('s2', running=True) == [('act', 's2')]       # no reward needed
    assert work.add_step('s3', running=True) == []                    # held: r2 not applied
    assert work.add_reward('r2') == [('learn', 'r2'), ('act', 's3')]
    assert work.add_step('s4', running=False) == []                   # waits for r3, then r4
    assert work.add_reward('r3') == [('learn', 'r3')]
    assert work.add_reward('r4') == [('close', 's4', 'r4')]


def test_reward_pipeline_pairs_rewards_that_come_first_by_order():
    work = RewardPipeline()
    assert work.add_reward('r1') == []                                # a latched reward
    assert work.add_reward('r2') == []
    assert work.add_step('s1', running=False) == [('close', 's1', 'r1')]
    assert work.add_step('s2', running=True) == [('act', 's2'), ('learn', 'r2')]


def test_unknown_or_unstamped_parts_are_errors():
    steps = StepAssembler(('scan',))
    with pytest.raises(ValueError, match='unknown part'):
        steps.add('odom', None, 1)
    with pytest.raises(ValueError, match='stamp_ns'):
        steps.add('scan', None)


# --- parameter files --------------------------------------------------------------------
def node_classes():
    from sim_node.node import SimNode
    from snn_nav.nodes.conductor import ConductorNode
    from snn_nav.nodes.controller import SNNControllerNode
    from snn_nav.nodes.qlearning import QLearningNode
    from snn_nav.nodes.reward import RewardNode
    return {'sim': SimNode, 'snn_controller': SNNControllerNode, 'qlearning': QLearningNode,
            'reward': RewardNode, 'conductor': ConductorNode}


@pytest.mark.parametrize('name', sorted(node_classes()))
def test_parameter_files_hold_every_declared_default(name):
    from snn_nav.launch import PARAMS_FILES, config_dir
    cls = node_classes()[name]
    data = yaml.safe_load((config_dir() / PARAMS_FILES[name]).read_text())
    assert data[name]['ros__parameters'] == {p.name: p.default for p in cls.PARAMETERS}

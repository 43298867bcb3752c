"""model.md section 5 rewards by hand, and model.md section 6's routing table."""
import numpy as np
import pytest

from sim_node.observation import Observation
from sim_node.world import Outcome
from snn_nav.snn.config import RewardConfig, snn_config
from snn_nav.snn.rewards import GROUP_NAMES, group_rewards, motor_rewards, obstacle_side, route

A_RULE = RewardConfig(k=0.3)
M_RULE = RewardConfig(k=1.3)
FAR = [3.0] * 5                          # metres, right to left: nothing within d_safe


def obs(ranges_m=FAR, distance_m=7.0, bearing_rad=0.0):
    return Observation(ranges_m=ranges_m, target_distance_m=distance_m,
                       target_bearing_rad=bearing_rad)


def test_nothing_near_gives_nothing():
    assert motor_rewards(obs(), Outcome.RUNNING, M_RULE) == (0.0, 0.0)


@pytest.mark.parametrize('cfg', [A_RULE, M_RULE])
def test_obstacle_on_the_right_speeds_up_the_right_motor(cfg):
    """Nearest 40 px on the right diagonal: r1 = 0.6 + k to the right motor, r2 to the left."""
    r_left, r_right = motor_rewards(obs([3.0, 0.4, 3.0, 3.0, 3.0]), 'running', cfg)
    assert r_right == pytest.approx(0.6 + cfg.k, abs=1e-6)
    assert r_left == pytest.approx(-0.6 - cfg.k, abs=1e-6)


def test_obstacle_on_the_left_swaps_them():
    r_left, r_right = motor_rewards(obs([3.0, 3.0, 3.0, 3.0, 0.75]), 'running', M_RULE)
    assert r_left == pytest.approx(0.25 + 1.3, abs=1e-6)
    assert r_right == pytest.approx(-0.25 - 1.3, abs=1e-6)


def test_front_obstacle_counts_for_the_side_with_the_closer_diagonal():
    assert obstacle_side(np.array([300.0, 150.0, 50.0, 120.0, 300.0])) == 'left'
    assert obstacle_side(np.array([300.0, 120.0, 50.0, 150.0, 300.0])) == 'right'
    assert obstacle_side(np.array([300.0, 120.0, 50.0, 120.0, 300.0])) == 'right'


@pytest.mark.parametrize('ranges_px, nearest_reading, nearest_interval', [
    # The left beam is nearer by px, in the same interval: the network sees both sides
    # alike, so the interval rule compares the diagonals, then goes right.
    ([60.0, 300.0, 300.0, 300.0, 50.0], 'left', 'right'),
    ([60.0, 300.0, 300.0, 150.0, 50.0], 'left', 'left'),
    # The front beam is nearest: by px its closer diagonal decides; by interval the
    # nearer side does, the front beam on neither.
    ([300.0, 300.0, 40.0, 250.0, 90.0], 'left', 'left'),
    ([150.0, 250.0, 40.0, 220.0, 300.0], 'left', 'right'),
    ([300.0, 300.0, 40.0, 300.0, 300.0], 'right', 'right'),
])
def test_the_interval_side_rule_decides_by_what_the_network_sees(ranges_px, nearest_reading,
                                                                 nearest_interval):
    ranges = np.array(ranges_px)
    assert obstacle_side(ranges, 'nearest_reading') == nearest_reading
    assert obstacle_side(ranges, 'nearest_interval') == nearest_interval


@pytest.mark.parametrize('bearing_rad, motor', [(-np.pi / 2, 0), (np.pi / 2, 1)])
def test_push_pull_r3_also_slows_the_other_motor(bearing_rad, motor):
    cfg = RewardConfig(k=1.3, target_reward='push_pull')
    rewards = motor_rewards(obs(distance_m=1.0, bearing_rad=bearing_rad), 'running', cfg)
    assert rewards[motor] == pytest.approx(1.5, abs=1e-6)
    assert rewards[1 - motor] == pytest.approx(-1.5, abs=1e-6)


def test_r3_everywhere_is_its_offset_beyond_d_tar():
    """Target 500 px away on the right: no r3 in the paper's range; r3_offset beyond it."""
    far_right = obs(distance_m=5.0, bearing_rad=-np.pi / 2)
    assert motor_rewards(far_right, 'running', M_RULE) == (0.0, 0.0)
    cfg = RewardConfig(k=1.3, target_reward_range='everywhere')
    assert motor_rewards(far_right, 'running', cfg) == (1.0, 0.0)
    near_right = obs(distance_m=1.0, bearing_rad=-np.pi / 2)      # within d_tar: as before
    assert motor_rewards(near_right, 'running', cfg) == motor_rewards(near_right, 'running',
                                                                      M_RULE)


@pytest.mark.parametrize('bearing_rad, motor', [(-np.pi / 2, 0), (np.pi / 2, 1)])
def test_target_to_one_side_rewards_the_motor_that_turns_towards_it(bearing_rad, motor):
    """Target 100 px away: r3 = (200 - 100)/200 + 1 = 1.5; region 2 (right) -> left motor."""
    rewards = motor_rewards(obs(distance_m=1.0, bearing_rad=bearing_rad), 'running', M_RULE)
    assert rewards[motor] == pytest.approx(1.5, abs=1e-6)
    assert rewards[1 - motor] == 0.0


@pytest.mark.parametrize('bearing_rad', [0.0, np.pi])
def test_target_ahead_or_behind_gives_no_r3(bearing_rad):
    assert motor_rewards(obs(distance_m=1.0, bearing_rad=bearing_rad), 'running',
                         M_RULE) == (0.0, 0.0)


def test_r3_adds_to_r1_r2():
    """Obstacle right at 50 px (A rule) and the target 50 px away on the right."""
    r_left, r_right = motor_rewards(obs([0.5, 3.0, 3.0, 3.0, 3.0], 0.5, -np.pi / 2),
                                    'running', A_RULE)
    assert r_left == pytest.approx(-0.5 - 0.3 + 0.75 + 1.0, abs=1e-6)
    assert r_right == pytest.approx(0.5 + 0.3, abs=1e-6)


def test_terminal_outcomes():
    near = obs([0.1] * 5)
    assert motor_rewards(near, Outcome.COLLISION, M_RULE) == (-2.0, -2.0)
    assert motor_rewards(near, Outcome.ARRIVAL, M_RULE) == (2.0, 2.0)
    assert motor_rewards(near, Outcome.TIMEOUT, M_RULE) == (0.0, 0.0)
    with pytest.raises(ValueError, match='outcome'):
        motor_rewards(near, 'crashed', M_RULE)


# (path, input-to-hidden sign, hidden-to-motor sign): model.md section 6's table.
SIGN_TABLE = [('I', 'I', +1, -1), ('I', 'E', -1, +1), ('E', 'I', -1, -1), ('E', 'E', +1, +1)]


@pytest.mark.parametrize('pre, hidden, ih_sign, ho_sign', SIGN_TABLE)
def test_fine_routing_follows_the_sign_table(pre, hidden, ih_sign, ho_sign):
    r_left, r_right = 0.7, -1.9
    routed = dict(zip(GROUP_NAMES, route(r_left, r_right, 'fine')))
    for motor, r in (('left', r_left), ('right', r_right)):
        assert routed[f'{motor}/in{pre}_hid{hidden}'] == ih_sign * r
        assert routed[f'{motor}/hid{hidden}_motor'] == ho_sign * r


def test_global_routing_is_unsigned():
    routed = route(0.7, -1.9, 'global')
    assert np.all(routed[:6] == 0.7) and np.all(routed[6:] == -1.9)
    with pytest.raises(ValueError, match='routing'):
        route(1.0, 1.0, 'local')


def test_group_rewards_is_motor_rewards_then_route():
    cfg = snn_config('S3', {'reward.routing': 'global'})
    observation = obs([3.0, 0.4, 3.0, 3.0, 3.0])
    expected = route(*motor_rewards(observation, 'running', cfg.reward), 'global')
    np.testing.assert_array_equal(group_rewards(observation, 'running', cfg), expected)
    assert group_rewards(observation, 'running', cfg).shape == (len(GROUP_NAMES),)

"""Q-learning (model.md section 8): the reward, and the update against a hand-worked two-state example."""
import numpy as np
import pytest

from sim_node.observation import Observation
from sim_node.world import Outcome
from snn_nav.experiments.qlearning import ACTIONS_DEG, QLearningAgent, QLearningConfig, q_reward
from snn_nav.snn.encoding import state_index

FAR = Observation(ranges_m=[3.0] * 5, target_distance_m=7.9, target_bearing_rad=0.0)
# Target 100 px away: r = (200 - 100) / 200 = 0.5; obstacles out of range.
NEAR_TARGET = Observation(ranges_m=[3.0] * 5, target_distance_m=1.0, target_bearing_rad=0.0)


def test_reward_terms_by_hand():
    cfg = QLearningConfig()
    assert q_reward(FAR, Outcome.RUNNING, cfg) == 0.0
    assert q_reward(NEAR_TARGET, Outcome.RUNNING, cfg) == pytest.approx(0.5)
    # Nearest obstacle 40 px: -(100 - 40) / 100 = -0.6; target 150 px: +0.25.
    both = Observation(ranges_m=[3.0, 0.4, 2.0, 3.0, 3.0], target_distance_m=1.5,
                       target_bearing_rad=0.0)
    assert q_reward(both, Outcome.RUNNING, cfg) == pytest.approx(-0.6 + 0.25, abs=1e-6)
    assert q_reward(both, Outcome.COLLISION, cfg) == -2.0
    assert q_reward(both, Outcome.ARRIVAL, cfg) == 2.0
    assert q_reward(both, Outcome.TIMEOUT, cfg) == 0.0


def test_update_matches_a_hand_worked_two_state_example():
    """Two trials A -> B -> end, greedy (epsilon 0), alpha 0.5, discount 0.9.

    Trial 1: Q[A,a] = 0.5 * (0.5 + 0.9 * 0) = 0.25; Q[B,b] = 0.5 * 2 = 1.0 (arrival).
    Trial 2 (greedy picks the same a, b): Q[A,a] = 0.25 + 0.5 * (0.5 + 0.9 * 1.0 - 0.25)
    = 0.825; Q[B,b] = 1.0 + 0.5 * (-2 - 1.0) = -0.5 (collision).
    """
    cfg = QLearningConfig(alpha=0.5, discount=0.9, epsilon=0.0)
    agent = QLearningAgent(cfg, np.random.default_rng(3))
    s_a, s_b = state_index(FAR), state_index(NEAR_TARGET)
    assert s_a != s_b

    def trial(terminal_reward):
        agent.begin_trial()
        a = ACTIONS_DEG.index(agent.step(FAR, q_reward(FAR, Outcome.RUNNING, cfg), True).theta_deg)
        b = ACTIONS_DEG.index(
            agent.step(NEAR_TARGET, q_reward(NEAR_TARGET, Outcome.RUNNING, cfg), True).theta_deg)
        agent.end_trial(terminal_reward, True)
        return a, b

    a, b = trial(2.0)
    assert agent.q[s_a, a] == pytest.approx(0.25)
    assert agent.q[s_b, b] == pytest.approx(1.0)
    assert np.count_nonzero(agent.q) == 2
    assert trial(-2.0) == (a, b)
    assert agent.q[s_a, a] == pytest.approx(0.825)
    assert agent.q[s_b, b] == pytest.approx(-0.5)
    assert np.count_nonzero(agent.q) == 2


def test_testing_is_greedy_and_frozen(tmp_path):
    cfg = QLearningConfig()
    agent = QLearningAgent(cfg, np.random.default_rng(0))
    s = state_index(FAR)
    agent.q[s] = (0.0, 0.0, 1.0)
    before = agent.q.copy()
    agent.begin_trial()
    for _ in range(50):
        assert agent.step(FAR, 1.0, learning=False).theta_deg == 30.0
    agent.end_trial(2.0, learning=False)
    np.testing.assert_array_equal(agent.q, before)


def test_exploration_rate_is_epsilon():
    agent = QLearningAgent(QLearningConfig(epsilon=0.3), np.random.default_rng(1))
    agent.q[state_index(FAR)] = (1.0, 0.0, 0.0)
    thetas = []
    for _ in range(6000):
        agent.begin_trial()          # one-step trials: no update, the table stays as set
        thetas.append(agent.step(FAR, 0.0, learning=True).theta_deg)
    # Forward is greedy; a random action is a turn with probability 2/3: 0.3 * 2/3 = 0.2.
    turns = np.mean(np.asarray(thetas) != 0.0)
    assert turns == pytest.approx(0.2, abs=0.02)


def test_save_load_round_trip(tmp_path):
    agent = QLearningAgent(QLearningConfig(alpha=0.2), np.random.default_rng(5))
    agent.q[7] = (1.0, -2.0, 0.5)
    agent.save(tmp_path / 'q.npz')
    loaded = QLearningAgent.load(tmp_path / 'q.npz')
    np.testing.assert_array_equal(loaded.q, agent.q)
    assert loaded.cfg == agent.cfg
    assert loaded.rng.random() == agent.rng.random()


def test_bad_config_is_named():
    with pytest.raises(ValueError, match='epsilon'):
        QLearningConfig(epsilon=1.5)

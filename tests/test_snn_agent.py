"""The SNN agent: a step-by-step reference, seeds, persistence, terminal rewards, bounds."""
import math

import numpy as np
import pytest

from sim_node.observation import Observation
from snn_nav.experiments.qlearning import QLearningConfig
from snn_nav.snn.agent import SNNAgent
from snn_nav.snn.config import snn_config
from snn_nav.snn.lif import _add_rows, lif_step
from snn_nav.snn.poisson import poisson_spikes
from snn_nav.snn.rewards import GROUP_NAMES, route

OBS = Observation(ranges_m=[0.8, 1.5, 2.5, 0.6, 2.2], target_distance_m=1.5,
                  target_bearing_rad=-1.0)
REWARD = route(1.2, -0.9)


def agent_of(method='S4', seed=0, overrides=None):
    return SNNAgent(snn_config(method, overrides), np.random.default_rng(seed))


def steps_of(train, n_steps):
    ptr, neurons = train
    return [neurons[ptr[s]:ptr[s + 1]] for s in range(n_steps)]


class ReferenceSNN:
    """The same model, one millisecond at a time, with dense eligibility matrices."""

    def __init__(self, agent):
        self.cfg, self.layout, self.lif = agent.cfg, agent.layout, agent.lif
        self.m = [agent.m_ih.copy(), agent.m_ho.copy()]
        self.state = {k: v.copy() for k, v in agent.state.items()}

    def window(self, rng, group_rates_hz, reward):
        sim, plasticity, layout, st = (self.cfg.simulation, self.cfg.plasticity, self.layout,
                                       self.state)
        n_steps, dt = sim.steps_per_window, sim.dt_ms
        inputs = steps_of(poisson_spikes(np.asarray(group_rates_hz)[layout.input_group],
                                         n_steps, dt, rng), n_steps)
        w_ih = layout.sign_input[:, None] * self.m[0]
        w_ho = layout.sign_hidden[:, None] * self.m[1]
        d_plus, d_minus = math.exp(-dt / plasticity.tau_plus_ms), \
            math.exp(-dt / plasticity.tau_minus_ms)
        d_z = math.exp(-dt / plasticity.tau_z_ms)
        step_integral = plasticity.tau_z_ms * (1 - d_z)
        integrals = [np.zeros_like(st['z_ih']), np.zeros_like(st['z_ho'])]
        projections = [('p_plus_input', 'p_minus_hidden', 'z_ih'),
                       ('p_plus_hidden', 'p_minus_motor', 'z_ho')]
        hidden_spikes, motor_spikes = [], []
        buffer_h, buffer_m = np.empty(layout.n_hidden), np.empty(2)
        spiked_h, spiked_m = np.empty(layout.n_hidden, np.int64), np.empty(2, np.int64)
        for s in range(n_steps):
            _add_rows(w_ih, inputs[s], inputs[s].size, buffer_h)
            n_h = lif_step(st['v_hidden'], st['refractory_hidden'], buffer_h,
                           *self.lif.as_tuple(), spiked_h)
            hidden = spiked_h[:n_h].copy()
            _add_rows(w_ho, hidden, n_h, buffer_m)
            n_m = lif_step(st['v_motor'], st['refractory_motor'], buffer_m,
                           *self.lif.as_tuple(), spiked_m)
            motor = spiked_m[:n_m].copy()
            hidden_spikes.append(hidden)
            motor_spikes.append(motor)
            for (plus, minus, z), integral, pre, post in zip(
                    projections, integrals, (inputs[s], hidden), (hidden, motor)):
                integral += st[z] * step_integral
                st[plus] *= d_plus
                st[minus] *= d_minus
                st[z] *= d_z
                st[z][pre, :] += st[minus][None, :]
                st[plus][pre] += plasticity.a_plus_mv
                st[z][:, post] += st[plus][:, None]
                st[minus][post] += plasticity.a_minus_mv
        per_group = np.append(reward, 0.0)
        for m, integral, group, bound in zip(self.m, integrals,
                                             (layout.group_ih, layout.group_ho),
                                             (layout.bound_ih_mv, layout.bound_ho_mv)):
            m[:] = np.clip(m * np.exp(plasticity.gamma * per_group[group] * integral), 0, bound)
        return hidden_spikes, motor_spikes


def test_window_matches_the_step_by_step_reference():
    """Same random numbers: the same spikes exactly, weights equal to 1e-9 relative."""
    agent = agent_of(overrides={'plasticity.gamma_multiplicative': 2e-3})
    reference = ReferenceSNN(agent)
    reference_rng = np.random.default_rng(0)
    reference_rng.bit_generator.state = agent.rng.bit_generator.state
    m_start = agent.m_ih.copy()
    rates = [[50.0, 100.0, 0.0, 50.0, 100.0, 75.0, 25.0], [100.0] * 7, [0.0] * 5 + [25.0, 100.0]]
    for window_rates in rates:
        window = agent.run_window(window_rates, REWARD, True)
        hidden, motor = reference.window(reference_rng, window_rates, REWARD)
        n_steps = len(hidden)
        assert [list(a) for a in steps_of(window.hidden_train, n_steps)] == \
            [list(a) for a in hidden]
        assert [list(a) for a in steps_of(window.motor_train, n_steps)] == \
            [list(a) for a in motor]
        np.testing.assert_allclose(agent.m_ih, reference.m[0], rtol=1e-9, atol=0)
        np.testing.assert_allclose(agent.m_ho, reference.m[1], rtol=1e-9, atol=0)
    assert sum(map(len, hidden)) > 0 and sum(map(len, motor)) > 0
    assert np.abs(agent.m_ih / np.maximum(m_start, 1e-12) - 1).max() > 1e-3   # weights moved


def run_steps(agent, n, learning=True):
    return [agent.step(OBS, REWARD, learning) for _ in range(n)]


def test_same_seed_same_spikes_and_different_seed_different_spikes():
    first, second, other = agent_of(seed=3), agent_of(seed=3), agent_of(seed=4)
    a, b, c = run_steps(first, 4), run_steps(second, 4), run_steps(other, 4)
    for x, y in zip(a, b):
        assert x.theta_deg == y.theta_deg
        np.testing.assert_array_equal(x.group_spike_counts, y.group_spike_counts)
    assert any(not np.array_equal(x.group_spike_counts, z.group_spike_counts)
               for x, z in zip(a, c))
    np.testing.assert_array_equal(first.m_ih, second.m_ih)


def test_save_and_load_reload_bit_identical(tmp_path):
    agent = agent_of('S3', seed=11)
    run_steps(agent, 3)
    agent.save(tmp_path / 'agent.npz')
    loaded = SNNAgent.load(tmp_path / 'agent.npz')
    assert loaded.cfg == agent.cfg
    np.testing.assert_array_equal(loaded.m_ih, agent.m_ih)
    assert loaded.rng.bit_generator.state == agent.rng.bit_generator.state
    for x, y in zip(run_steps(agent, 3), run_steps(loaded, 3)):
        assert x.theta_deg == y.theta_deg
        np.testing.assert_array_equal(x.group_spike_counts, y.group_spike_counts)
    np.testing.assert_array_equal(loaded.m_ih, agent.m_ih)
    np.testing.assert_array_equal(loaded.m_ho, agent.m_ho)
    with np.load(tmp_path / 'agent.npz', allow_pickle=False) as data:
        assert 'config_yaml' in data.files


def test_a_checkpoint_between_trials_holds_no_network_state_and_loses_nothing(tmp_path):
    """After end_trial the network is at rest, as the next trial starts: the save leaves
    its state out, and the reloaded agent's next trial is the original's, bit for bit."""
    agent = agent_of('S4', seed=12)
    run_steps(agent, 3)
    agent.end_trial(route(-2.0, -2.0), True)
    agent.save(tmp_path / 'rest.npz')
    with np.load(tmp_path / 'rest.npz', allow_pickle=False) as data:
        assert not [name for name in data.files if name.startswith('state_')]
    loaded = SNNAgent.load(tmp_path / 'rest.npz')
    for a in (agent, loaded):
        a.begin_trial()
    for x, y in zip(run_steps(agent, 3), run_steps(loaded, 3)):
        assert x.theta_deg == y.theta_deg
        np.testing.assert_array_equal(x.group_spike_counts, y.group_spike_counts)
    np.testing.assert_array_equal(loaded.m_ih, agent.m_ih)
    for name, value in agent.state.items():
        np.testing.assert_array_equal(loaded.state[name], value)
    agent.save(tmp_path / 'active.npz')               # mid-trial: the state is written
    with np.load(tmp_path / 'active.npz', allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files if name != 'state_z_ih'}
    assert 'state_v_hidden' in arrays
    np.savez(tmp_path / 'partial.npz', **arrays)
    with pytest.raises(ValueError, match='partial.npz: its network state lacks z_ih'):
        SNNAgent.load(tmp_path / 'partial.npz')


def test_terminal_reward_acts_on_the_eligibility_left():
    """end_trial: m <- m exp(gamma r tau_z z(t_end)), per synapse (M rule)."""
    agent = agent_of()
    run_steps(agent, 2)
    z_ih, m_ih = agent.state['z_ih'].copy(), agent.m_ih.copy()
    terminal = route(-2.0, -2.0)
    agent.end_trial(terminal, True)
    r = np.append(terminal, 0.0)[agent.layout.group_ih]
    gamma, tau_z = agent.cfg.plasticity.gamma, agent.cfg.plasticity.tau_z_ms
    expected = np.clip(m_ih * np.exp(gamma * r * tau_z * z_ih), 0, agent.layout.bound_ih_mv)
    np.testing.assert_allclose(agent.m_ih, expected, rtol=1e-12)
    assert not np.array_equal(agent.m_ih, m_ih)
    frozen = agent.m_ih.copy()
    agent.end_trial(terminal, False)
    np.testing.assert_array_equal(agent.m_ih, frozen)


def test_testing_steps_leave_weights_alone_and_begin_trial_resets_state():
    agent = agent_of()
    weights = agent.m_ih.copy()
    run_steps(agent, 2, learning=False)
    np.testing.assert_array_equal(agent.m_ih, weights)
    run_steps(agent, 1)
    agent.begin_trial()
    assert np.all(agent.state['z_ih'] == 0) and np.all(agent.state['p_minus_hidden'] == 0)
    assert np.all(agent.state['v_hidden'] == agent.cfg.neuron.v_rest_mv)


@pytest.mark.parametrize('method', ['S1', 'S4'])
def test_weights_stay_within_bounds_over_long_runs(method):
    """A hundred windows of strong random rewards at high rates: weights reach the bounds
    but never leave them."""
    gamma = {'plasticity.gamma_additive': 5e-3, 'plasticity.gamma_multiplicative': 5e-3}
    agent = agent_of(method, seed=2, overrides=gamma)
    rng = np.random.default_rng(9)
    layout = agent.layout
    at_upper = np.zeros(agent.m_ih.shape, dtype=bool)
    for _ in range(100):
        agent.run_window(np.full(7, 100.0), route(*rng.uniform(-2, 2, 2)), True)
        for m, bound in ((agent.m_ih, layout.bound_ih_mv), (agent.m_ho, layout.bound_ho_mv)):
            assert np.all(m >= 0) and np.all(m <= bound)
        at_upper |= agent.m_ih == layout.bound_ih_mv
    assert at_upper.any()
    assert np.all(agent.m_ho[layout.bound_ho_mv == 0] == 0)      # absent synapses stay absent


def test_steering_and_spike_counts():
    agent = agent_of()
    assert agent.steering_deg(np.array([30.0, 10.0])) == 20.0    # f_l > f_r turns right
    assert agent.steering_deg(np.array([0.0, 400.0])) == -90.0   # clipped
    step = agent.step(OBS, REWARD, True)
    assert step.group_spike_counts.shape == (len(agent.spike_group_names),)
    window_s = agent.cfg.simulation.window_ms / 1000.0
    np.testing.assert_allclose(step.motor_rates_hz, step.group_spike_counts[-2:] / window_s)
    assert step.theta_deg == agent.steering_deg(step.motor_rates_hz)
    # Ultrasonic readings 0.8 m and 0.6 m fall in the 0 Hz interval: those groups are silent.
    assert step.group_spike_counts[0] == 0 and step.group_spike_counts[3] == 0


def test_bad_reward_is_named():
    agent = agent_of()
    with pytest.raises(ValueError, match=f'{len(GROUP_NAMES)} finite values'):
        agent.step(OBS, np.zeros(3), True)
    with pytest.raises(TypeError, match='SNNConfig'):
        SNNAgent(QLearningConfig(), np.random.default_rng(0))


def test_act_then_learn_is_step_bit_for_bit():
    """The pipelined split (act now, learn when the reward comes) changes nothing."""
    stepped, split = agent_of('S4', seed=5), agent_of('S4', seed=5)
    rewards = [route(1.2, -0.9), route(0.0, 0.0), route(-1.5, 0.4)]
    for learning in (True, False):
        for agent in (stepped, split):
            agent.begin_trial()
        for reward in rewards:
            expected = stepped.step(OBS, reward, learning)
            got = split.act(OBS, learning)
            if learning:
                split.learn(reward)
            assert got.theta_deg == expected.theta_deg
            np.testing.assert_array_equal(got.group_spike_counts, expected.group_spike_counts)
        for agent in (stepped, split):
            agent.end_trial(route(-2.0, -2.0), learning)
        np.testing.assert_array_equal(split.m_ih, stepped.m_ih)
        np.testing.assert_array_equal(split.m_ho, stepped.m_ho)
        for name, value in stepped.state.items():
            np.testing.assert_array_equal(split.state[name], value)
        assert split.rng.bit_generator.state == stepped.rng.bit_generator.state


def test_a_learning_window_must_be_learned_before_anything_else():
    agent = agent_of()
    with pytest.raises(RuntimeError, match='act'):
        agent.learn(REWARD)                                  # nothing to apply
    agent.act(OBS, learning=False)
    with pytest.raises(RuntimeError, match='act'):
        agent.learn(REWARD)                                  # a testing window learns nothing
    agent.act(OBS, learning=True)
    for misuse in (lambda: agent.act(OBS, True), lambda: agent.end_trial(REWARD, True),
                   agent.begin_trial):
        with pytest.raises(RuntimeError, match='awaits its reward'):
            misuse()
    with pytest.raises(ValueError, match='finite values'):
        agent.learn(np.zeros(3))                             # still pending after a bad one
    agent.learn(REWARD)
    agent.end_trial(REWARD, True)


def test_warm_up_leaves_the_agent_as_it_was():
    """warm_up runs its windows on a copy: weights, network state and RNG are untouched,
    so a warmed agent goes on bit for bit as its twin that was not warmed."""
    warmed, twin = agent_of('S4', seed=8), agent_of('S4', seed=8)
    for agent in (warmed, twin):
        run_steps(agent, 2)
    warmed.warm_up()
    np.testing.assert_array_equal(warmed.m_ih, twin.m_ih)
    for name, value in twin.state.items():
        np.testing.assert_array_equal(warmed.state[name], value)
    assert warmed.rng.bit_generator.state == twin.rng.bit_generator.state
    for x, y in zip(run_steps(warmed, 3), run_steps(twin, 3)):
        assert x.theta_deg == y.theta_deg
    np.testing.assert_array_equal(warmed.m_ih, twin.m_ih)
    np.testing.assert_array_equal(warmed.m_ho, twin.m_ho)


def test_a_reward_baseline_subtracts_the_running_mean_of_each_groups_reward():
    """With reward_baseline_tau_steps = 2 the rule sees r, then r - r/2, r - 3r/4: the
    same weights, bit for bit, as the paper's rule given those rewards (halves and
    quarters of +-1 and +-0.5 are exact in binary)."""
    reward = route(1.0, -0.5)
    centred = agent_of(seed=5, overrides={'plasticity.reward_baseline_tau_steps': 2.0})
    plain = agent_of(seed=5)
    for used in (reward, reward / 2, reward / 4):
        centred.step(OBS, reward, True)
        plain.step(OBS, used, True)
        np.testing.assert_array_equal(centred.m_ih, plain.m_ih)
        np.testing.assert_array_equal(centred.m_ho, plain.m_ho)
    np.testing.assert_array_equal(centred.reward_baseline, reward * 7 / 8)
    np.testing.assert_array_equal(plain.reward_baseline, np.zeros(len(GROUP_NAMES)))


def test_the_reward_baseline_is_saved_and_a_file_without_it_is_named(tmp_path):
    agent = agent_of('S4x', seed=2)
    run_steps(agent, 2)
    agent.save(tmp_path / 'agent.npz')
    loaded = SNNAgent.load(tmp_path / 'agent.npz')
    np.testing.assert_array_equal(loaded.reward_baseline, agent.reward_baseline)
    assert np.any(agent.reward_baseline)
    for x, y in zip(run_steps(agent, 2), run_steps(loaded, 2)):
        np.testing.assert_array_equal(x.group_spike_counts, y.group_spike_counts)
    np.testing.assert_array_equal(loaded.m_ih, agent.m_ih)
    with np.load(tmp_path / 'agent.npz') as data:
        np.savez(tmp_path / 'old.npz', **{k: data[k] for k in data.files
                                          if k != 'reward_baseline'})
    with pytest.raises(ValueError, match='old.npz.*reward_baseline'):
        SNNAgent.load(tmp_path / 'old.npz')

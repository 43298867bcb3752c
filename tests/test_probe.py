"""The policy probe: known answers from hand-set weights and a hand-set Q-table, the
files `snn-nav probe` and `snn-nav run` write, and bad input."""
import json

import numpy as np
import pytest

from snn_nav.cli import main as snn_nav
from snn_nav.experiments.probe import PATTERN_NAMES, probe, target_side_difference_deg
from snn_nav.experiments.qlearning import ACTIONS_DEG, QLearningAgent, QLearningConfig
from snn_nav.snn.agent import SNNAgent
from snn_nav.snn.config import snn_config
from snn_nav.snn.encoding import input_groups

REQUIRED = ('clear/target_ahead', 'clear/target_right', 'clear/target_behind',
            'clear/target_left', 'far/target_right', 'far/target_left',
            'obstacle_right/near', 'obstacle_left/near', 'obstacle_front/near',
            'obstacle_right/mid', 'obstacle_left/mid')


def wired_agent(method, source_group, motor):
    """An SNN whose only synapses run from one input group's E neurons to one motor's
    hidden E half (5 mV) and on to that motor (5 mV): that group alone steers."""
    cfg = snn_config(method)
    agent = SNNAgent(cfg, np.random.default_rng(0))
    layout, m_ih, m_ho = agent.layout, np.zeros_like(agent.m_ih), np.zeros_like(agent.m_ho)
    group = input_groups(cfg.network).index(source_group)
    sources = (layout.input_group == group) & (layout.sign_input > 0)
    half = (layout.hidden_motor == motor) & (layout.sign_hidden > 0)
    m_ih[np.ix_(sources, half)] = layout.bound_ih_mv[np.ix_(sources, half)]
    m_ho[half, motor] = layout.bound_ho_mv[half, motor]
    return SNNAgent(cfg, np.random.default_rng(0), magnitudes=(m_ih, m_ho))


def by_name(document):
    return {p['name']: p for p in document['patterns']}


def test_a_clear_left_beam_wired_to_the_right_motor_turns_left_exactly_when_it_is_clear():
    # S4 encodes a clear beam fast (0/50/100 Hz for near/mid/far): the left beam's group
    # fires unless the left is near, and drives only the right motor, so theta is
    # -90 (clipped: the motor fires near 300 Hz) wherever the left is clear, and 0 where
    # the left is near (no input reaches any neuron).
    patterns = by_name(probe(wired_agent('S4', 'us_left', motor=1), windows=5))
    assert set(REQUIRED) <= set(patterns)
    for name, pattern in patterns.items():
        expected = 0.0 if name == 'obstacle_left/near' else -90.0
        assert pattern['theta_mean_deg'] == expected, name
        assert pattern['theta_sd_deg'] == 0.0 and pattern['windows'] == 5
    assert patterns['obstacle_right/near']['learned'] is True      # wants left: -90
    assert patterns['clear/target_right']['learned'] is False      # wants right: -90
    assert patterns['obstacle_left/near']['learned'] is False      # no turn at all
    assert patterns['clear/target_ahead']['learned'] is None       # nothing asked


def test_a_bearing_pair_wired_to_the_opposite_motor_seeks_the_target():
    # S4x's 'target_right' group fires only with the target on the right (graded by the
    # bearing); wired to the left motor it turns the robot right, and only then.
    document = probe(wired_agent('S4x', 'target_right', motor=0), windows=5)
    patterns = by_name(document)
    for name in ('clear/target_right', 'far/target_right'):
        assert patterns[name]['theta_mean_deg'] == 90.0 and patterns[name]['learned'] is True
    for name in ('clear/target_left', 'far/target_left', 'clear/target_ahead',
                 'obstacle_right/near', 'obstacle_left/mid'):
        assert patterns[name]['theta_mean_deg'] == 0.0, name
    assert target_side_difference_deg(document) == 90.0


def test_q_learning_is_probed_by_its_greedy_action_and_the_agent_is_left_alone():
    agent = QLearningAgent(QLearningConfig(), np.random.default_rng(0))
    agent.q[:, ACTIONS_DEG.index(30.0)] = 1.0           # 'turn right' best everywhere
    state = agent.rng.bit_generator.state
    document = probe(agent, windows=4)
    assert document['method'] == 'Q'
    assert all(p['theta_mean_deg'] == 30.0 and p['theta_sd_deg'] == 0.0
               for p in document['patterns'])
    assert agent.rng.bit_generator.state == state and agent.q.max() == 1.0


def test_probing_leaves_an_snn_as_it_was():
    agent = SNNAgent(snn_config('S4'), np.random.default_rng(3))
    m_ih, state = agent.m_ih.copy(), agent.rng.bit_generator.state
    first = probe(agent, windows=3)
    assert np.array_equal(agent.m_ih, m_ih) and agent.rng.bit_generator.state == state
    assert probe(agent, windows=3) == first                 # its own stream, seeded


def test_run_writes_the_probe_and_the_cli_reads_it_back(tmp_path, capsys):
    out = tmp_path / 'run'
    assert snn_nav(['run', '--method', 'S4', '--scenario', '1', '--learn', '1', '--test', '1',
                    '--out', str(out)]) == 0
    written = json.loads((out / 'probe.json').read_text())
    assert written['method'] == 'S4' and [p['name'] for p in written['patterns']] == \
        list(PATTERN_NAMES)
    assert (out / 'reflexes.png').stat().st_size > 0
    capsys.readouterr()
    assert snn_nav(['probe', str(out / 'agent.npz'), '--json', str(tmp_path / 'p.json'),
                    '--out', str(tmp_path / 'p.png')]) == 0
    table = capsys.readouterr().out
    assert 'obstacle_front/near' in table and 'target right - target left' in table
    assert json.loads((tmp_path / 'p.json').read_text()) == written    # same probe again
    assert (tmp_path / 'p.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.parametrize('content,problem', [(None, 'not an agent file'),
                                             (b'not a zip', 'not an agent file')])
def test_a_file_that_is_no_agent_is_named(tmp_path, capsys, content, problem):
    path = tmp_path / 'agent.npz'
    if content is None:
        np.savez(path, weights=np.zeros(3))
    else:
        path.write_bytes(content)
    assert snn_nav(['probe', str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and problem in err[0]

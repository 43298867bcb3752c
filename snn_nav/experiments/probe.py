"""What a trained agent does with fixed inputs: its reflexes (`snn-nav probe`).

Each pattern is one observation held still: every beam clear but one side, or the
target on one side. The agent answers it for a number of windows with plasticity off,
an SNN on a copy of itself with a Poisson stream of its own (so the agent is left as
it was), and the probe reports theta's mean and standard deviation over them. theta > 0
turns the robot right, as everywhere. A reflex counts as learned when theta has the
sign its pattern asks for and |theta| exceeds LEARNED_DEG.
"""
import json
import math
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from sim_node.observation import PX_PER_M, ULTRASONIC_RANGE_PX, Observation
from snn_nav.experiments.qlearning import QLearningAgent
from snn_nav.snn.agent import SNNAgent

CLEAR_PX = ULTRASONIC_RANGE_PX   # no echo
NEAR_PX, MID_PX = 50.0, 150.0    # inside the first and the second ultrasonic interval
TARGET_NEAR_PX, TARGET_FAR_PX = 150.0, 500.0   # within d_tar (200 px), and beyond it
LEARNED_DEG = 10.0
WINDOWS = 30


class Pattern(NamedTuple):
    """A fixed observation and the turn it asks for: 'right', 'left', 'either' (a turn
    one way or the other) or None (no expectation)."""
    name: str
    ranges_px: tuple          # right to left: -90, -45, 0, +45, +90 degrees
    target_distance_px: float
    target_bearing_deg: float  # counter-clockwise positive: > 0 is on the left
    wants: object

    def observation(self):
        return Observation(np.array(self.ranges_px) / PX_PER_M,
                           self.target_distance_px / PX_PER_M,
                           math.radians(self.target_bearing_deg))


def _ranges(**near):
    """Five ranges, every beam clear except those named (right, right_diag, front,
    left_diag, left)."""
    beams = ('right', 'right_diag', 'front', 'left_diag', 'left')
    return tuple(near.get(beam, CLEAR_PX) for beam in beams)


# The obstacle patterns put the target far ahead, where its side groups are silent.
PATTERNS = (
    Pattern('clear/target_ahead', _ranges(), TARGET_NEAR_PX, 0.0, None),
    Pattern('clear/target_right', _ranges(), TARGET_NEAR_PX, -90.0, 'right'),
    Pattern('clear/target_behind', _ranges(), TARGET_NEAR_PX, 180.0, 'either'),
    Pattern('clear/target_left', _ranges(), TARGET_NEAR_PX, 90.0, 'left'),
    Pattern('far/target_right', _ranges(), TARGET_FAR_PX, -90.0, 'right'),
    Pattern('far/target_left', _ranges(), TARGET_FAR_PX, 90.0, 'left'),
    Pattern('obstacle_right/near', _ranges(right=NEAR_PX, right_diag=NEAR_PX),
            TARGET_FAR_PX, 0.0, 'left'),
    Pattern('obstacle_left/near', _ranges(left=NEAR_PX, left_diag=NEAR_PX),
            TARGET_FAR_PX, 0.0, 'right'),
    Pattern('obstacle_front/near', _ranges(front=NEAR_PX), TARGET_FAR_PX, 0.0, 'either'),
    Pattern('obstacle_right/mid', _ranges(right=MID_PX, right_diag=MID_PX),
            TARGET_FAR_PX, 0.0, 'left'),
    Pattern('obstacle_left/mid', _ranges(left=MID_PX, left_diag=MID_PX),
            TARGET_FAR_PX, 0.0, 'right'),
)
PATTERN_NAMES = tuple(pattern.name for pattern in PATTERNS)
WANTS = {pattern.name: pattern.wants for pattern in PATTERNS}


def load_agent(path):
    """The agent a session saved (agent.npz): an SNNAgent or a QLearningAgent."""
    try:
        with np.load(path, allow_pickle=False) as data:
            names = set(data.files)
    except (OSError, ValueError) as error:
        raise ValueError(f'{path}: not an agent file ({error})') from error
    if 'config_yaml' in names:
        return SNNAgent.load(path)
    if 'config_json' in names:
        return QLearningAgent.load(path)
    raise ValueError(f'{path}: not an agent file (neither an SNN nor a Q-learning agent)')


def method_of(agent):
    return 'Q' if isinstance(agent, QLearningAgent) else agent.cfg.method


def probe(agent, windows=WINDOWS, seed=0):
    """theta over `windows` windows of every pattern: the probe.json document."""
    if windows < 1:
        raise ValueError(f'windows must be >= 1, got {windows}')
    answer = _snn_answer if isinstance(agent, SNNAgent) else _greedy_answer
    patterns = []
    for pattern in PATTERNS:
        thetas = answer(agent, pattern.observation(), windows, np.random.default_rng(seed))
        mean_deg = float(np.mean(thetas))
        patterns.append({'name': pattern.name, 'theta_mean_deg': mean_deg,
                         'theta_sd_deg': float(np.std(thetas)), 'windows': windows,
                         'wants': pattern.wants, 'learned': learned(mean_deg, pattern.wants)})
    return {'method': method_of(agent), 'learned_deg': LEARNED_DEG, 'patterns': patterns}


def _snn_answer(agent, obs, windows, rng):
    """The thetas of a copy of the SNN, from rest, one window after the other."""
    copy = SNNAgent(agent.cfg, rng, magnitudes=(agent.m_ih.copy(), agent.m_ho.copy()))
    return [copy.act(obs, learning=False).theta_deg for _ in range(windows)]


def _greedy_answer(agent, obs, windows, rng):
    """Q-learning's greedy action each time (ties drawn from `rng`, not the agent's)."""
    copy = QLearningAgent(agent.cfg, rng)
    copy.q = agent.q
    return [copy.step(obs, 0.0, learning=False).theta_deg for _ in range(windows)]


def learned(theta_deg, wants):
    """Whether a pattern's mean theta is the reflex it asks for (None: no reflex asked)."""
    if wants is None:
        return None
    if abs(theta_deg) <= LEARNED_DEG:
        return False
    return wants == 'either' or (theta_deg > 0) == (wants == 'right')


def by_pattern(document, key='theta_mean_deg'):
    """{pattern name: its `key` ('theta_mean_deg', 'learned', ...)} of a probe document."""
    return {p['name']: p[key] for p in document['patterns']}


def target_side_difference_deg(document):
    """theta(target on the right) - theta(target on the left), the target within d_tar:
    how much the target's side turns the robot (> 0: towards it)."""
    theta = by_pattern(document)
    return theta['clear/target_right'] - theta['clear/target_left']


def table_text(document):
    """The probe as a table for people."""
    lines = [f'{document["method"]}: theta (deg, > 0 turns right) over '
             f'{document["patterns"][0]["windows"]} windows per pattern, plasticity off',
             f'{"pattern":22s} {"mean":>7s} {"sd":>6s}  wants   learned']
    verdicts = {None: '-', True: 'yes', False: 'no'}
    for p in document['patterns']:
        lines.append(f'{p["name"]:22s} {p["theta_mean_deg"]:7.1f} {p["theta_sd_deg"]:6.1f}  '
                     f'{p["wants"] or "-":7s} {verdicts[p["learned"]]}')
    lines.append(f'target right - target left: {target_side_difference_deg(document):+.1f} deg')
    return '\n'.join(lines)


def write_probe(agent, out_dir, figure=True, windows=WINDOWS):
    """probe.json (and reflexes.png) of `agent` into out_dir; returns the document."""
    document = probe(agent, windows)
    out_dir = Path(out_dir)
    (out_dir / 'probe.json').write_text(json.dumps(document, indent=1))
    if figure:
        from snn_nav.experiments import plots
        plots.reflex_map(document, out_dir / 'reflexes.png')
    return document


def cli_probe(args):
    try:
        agent = load_agent(args.agent)
        document = probe(agent, args.windows, args.seed)
    except ValueError as error:
        print(f'snn-nav probe: {error}', file=sys.stderr)
        return 2
    print(table_text(document))
    if args.json:
        Path(args.json).write_text(json.dumps(document, indent=1))
    if args.out:
        from snn_nav.experiments import plots
        plots.reflex_map(document, args.out, title=f'{document["method"]}: {args.agent}')
    return 0

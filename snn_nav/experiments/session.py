"""One learning + testing session (model.md section 9): the one place the protocol is written.

Per trial: the world starts a trial, then each control step the agent gets the
observation and the reward computed from it, answers with a steering angle, and the
world moves; the outcome that ends the trial gives the terminal reward. Learning trials
have plasticity on (epsilon-greedy for Q-learning); testing trials freeze the agent.
The ROS conductor mirrors this loop over topics.
"""
import json
import sys
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np
from tqdm import tqdm

from sim_node.scenario import load_scenario
from sim_node.world import Outcome, World
from snn_nav.experiments import qlearning
from snn_nav.experiments import probe as policy_probe
from snn_nav.experiments.methods import method_config, method_family
from snn_nav.seeds import session_streams
from snn_nav.snn import config, rewards
from snn_nav.snn.agent import SNNAgent

PATH_DECIMALS = 2           # px; keeps result.json small without losing the trajectory


class Learner(NamedTuple):
    """An agent with its reward function of (obs, outcome) and what counts as a move."""
    agent: object
    reward_of: Callable
    movement_threshold_deg: float


def movement_threshold_deg(cfg):
    """|theta| above which a step is a steering movement (N_mv), for a method config.

    Every Q-learning turn action counts (model.md section 8), as does any SNN step above 1 deg;
    an SNN config may set its own (`steering.movement_threshold_deg`).
    """
    if isinstance(cfg, qlearning.QLearningConfig):
        return config.SteeringConfig.movement_threshold_deg
    return cfg.steering.movement_threshold_deg


def build_learner(method, overrides, streams):
    """The learner of a method (methods.METHODS) with its config overrides applied."""
    cfg = method_config(method, overrides)
    if method == 'Q':
        return Learner(qlearning.QLearningAgent(cfg, streams.policy),
                       lambda obs, outcome: qlearning.q_reward(obs, outcome, cfg),
                       movement_threshold_deg(cfg))
    return Learner(SNNAgent(cfg, streams.network),
                   lambda obs, outcome: rewards.group_rewards(obs, outcome, cfg),
                   movement_threshold_deg(cfg))


def run_trial(world, learner, schedule, learning):
    """One trial; its record: outcome, steps, steering moves and the path in px.

    The path holds the start and the position after each control step (steps + 1 points).
    """
    agent, reward_of = learner.agent, learner.reward_of
    obs = world.reset(schedule)
    agent.begin_trial()
    path = [world.pose[:2]]
    steering_moves = 0
    outcome = Outcome.RUNNING
    while outcome == Outcome.RUNNING:
        step = agent.step(obs, reward_of(obs, Outcome.RUNNING), learning)
        steering_moves += abs(step.theta_deg) > learner.movement_threshold_deg
        obs, outcome = world.step(step.theta_deg)
        path.append(world.pose[:2])
    agent.end_trial(reward_of(obs, outcome), learning)
    return trial_record(outcome, world.steps, steering_moves, path)


def trial_record(outcome, steps, steering_moves, path):
    """One trial of result.json (also built by the ROS conductor from topics)."""
    return {'outcome': str(getattr(outcome, 'value', outcome)), 'steps': int(steps),
            'steering_moves': int(steering_moves),
            'path': np.round(np.asarray(path, dtype=np.float64), PATH_DECIMALS).tolist()}


def session_phases(scenario, method, n_learn=None, n_test=None):
    """[(phase, trial count, start schedule, learning)] of a session, in order.

    None counts mean the paper's (model.md section 9); the ROS conductor plays the same list.
    """
    paper_learn, paper_test = scenario.trial_counts(method_family(method))
    phases = [('learning', paper_learn if n_learn is None else n_learn,
               scenario.learning_schedule, True),
              ('testing', paper_test if n_test is None else n_test, 'random', False)]
    for _, count, _, _ in phases:
        if count < 0:
            raise ValueError(f'trial counts must be >= 0, got {count}')
    return phases


def session_result(method, scenario, seed, trials):
    """The result.json dict of a session from its trial records (each with its phase);
    scenario None (a robot's session) is recorded as null."""
    sr_learning, nmv_learning = phase_metrics(trials, 'learning')
    sr_testing, nmv_testing = phase_metrics(trials, 'testing')
    if scenario is None:
        label = None
    else:
        label = scenario.number if scenario.number is not None else scenario.source
    return {'method': method, 'scenario': label,
            'seed': int(seed), 'sr_learning': sr_learning, 'sr_testing': sr_testing,
            'nmv_learning': nmv_learning, 'nmv_testing': nmv_testing, 'trials': trials}


def phase_metrics(trials, phase):
    """(SR as a fraction, mean steering moves) over one phase's trials; None if empty."""
    chosen = [trial for trial in trials if trial['phase'] == phase]
    if not chosen:
        return None, None
    successes = sum(trial['outcome'] == Outcome.ARRIVAL.value for trial in chosen)
    return successes / len(chosen), float(np.mean([t['steering_moves'] for t in chosen]))


class Session:
    """A world and an agent for one (method, scenario, seed); run() plays the protocol."""

    def __init__(self, method, scenario, seed, overrides=None):
        self.method = method
        self.scenario = load_scenario(str(scenario))
        self.seed = int(seed)
        streams = session_streams(self.seed)
        self.world = World(self.scenario, streams.world)
        self.learner = build_learner(method, overrides, streams)

    def run(self, n_learn=None, n_test=None, progress=True):
        phases = session_phases(self.scenario, self.method, n_learn, n_test)
        bar = tqdm(total=sum(count for _, count, _, _ in phases), unit='trial',
                   desc=f'{self.method} {self.scenario.name} seed {self.seed}',
                   disable=not progress)
        trials = []
        for phase, count, schedule, learning in phases:
            for _ in range(count):
                record = run_trial(self.world, self.learner, schedule, learning)
                trials.append({'phase': phase, **record})
                bar.update()
        bar.close()
        return session_result(self.method, self.scenario, self.seed, trials)


def run_session(method, scenario, seed, n_learn=None, n_test=None, overrides=None,
                progress=True, out_dir=None, figures=False, probe=False):
    """The result.json of `snn-nav run`; with out_dir, also written there (with figures).

    out_dir also gets the trained agent (agent.npz) and its policy probe (probe.json);
    figures: the trajectories of the last learning and the first testing trial, the
    learning curve, the probe's reflex map and, for an SNN, its weights before and after
    learning. probe: the returned dict also holds the probe (key 'probe'; result.json
    does not).
    """
    session = Session(method, scenario, seed, overrides)
    agent = session.learner.agent
    weights_before = weight_groups(agent)
    result = session.run(n_learn, n_test, progress)
    document = None
    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / 'result.json').write_text(json.dumps(result))
        agent.save(out_dir / 'agent.npz')
        document = policy_probe.write_probe(agent, out_dir, figure=figures)
        if figures:
            write_figures(result, session.scenario, out_dir, weights_before,
                          weight_groups(agent))
    if probe:
        result = {**result, 'probe': document or policy_probe.probe(agent)}
    return result


def weight_groups(agent):
    """A copy of an SNN's weights by synapse group (mV); None for Q-learning."""
    if not isinstance(agent, SNNAgent):
        return None
    return agent.weight_groups()


def write_figures(result, scenario, out_dir, weights_before, weights_after):
    """The session's PNGs (see run_session) into out_dir."""
    from snn_nav.experiments import plots
    label = f'{result["method"]}, {scenario.name}, seed {result["seed"]}'
    for phase, pick in (('learning', -1), ('testing', 0)):
        trials = [trial for trial in result['trials'] if trial['phase'] == phase]
        if trials:
            trial = trials[pick]
            plots.trajectory_figure(scenario, [trial], out_dir / f'trajectory_{phase}.png',
                                    f'{label}: a {phase} trial ({trial["outcome"]})')
    plots.learning_curve(result, out_dir / 'learning_curve.png')
    if weights_before is not None:
        plots.weight_histograms(weights_before, weights_after, out_dir / 'weights.png',
                                f'{label}: weights before and after learning')


def cli_run(args):
    try:
        overrides = config.load_overrides(args.config) if args.config else None
        result = run_session(args.method, args.scenario, args.seed, args.learn, args.test,
                             overrides, progress=True, out_dir=args.out,
                             figures=not args.no_figures)
    except ValueError as error:          # ScenarioError, ConfigError, bad counts
        print(f'snn-nav run: {error}', file=sys.stderr)
        return 2
    print(f'{result["method"]} scenario {result["scenario"]} seed {result["seed"]}: '
          f'SR learning {percent_text(result["sr_learning"])}, '
          f'testing {percent_text(result["sr_testing"])}; '
          f'N_mv testing {result["nmv_testing"]}; written to {args.out}/result.json')
    return 0


def percent_text(fraction):
    """A success rate for people: '63%', or 'n/a' for a phase with no trials."""
    return 'n/a' if fraction is None else f'{100 * fraction:.0f}%'

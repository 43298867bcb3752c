"""`snn-nav analyze BAG`: a recorded run's trials, SR, N_mv and figures, from the bag alone.

The bag holds everything needed: the scenario (latched /scenario/map), every step's
pose (/odom) and trial event (/trial/outcome: trial, step, outcome), the conductor's
latched /trial/state (phase, trial index and the steering-movement threshold), the
rewards and the motor rates. Trials are rebuilt by the conductor's own code
(`trial_rebuild`) from the steps matched by stamp (the copies the sim republishes for
late joiners dropped). So `summary.json` equals the run's own result.json in
`sr_learning`, `sr_testing`, `nmv_learning`, `nmv_testing` and `trials`. A robot's run
(the robot bridge's, run_robot.py) has no scenario, and its steps' poses are on
/trial/odom (the robot's own /odom is not per step): where a bag has /trial/odom, the
trials are rebuilt from it, and without /scenario/map the paths are drawn alone, in
the odom frame.

Reading and decoding need no ROS graph, start no node and import no rclpy: a bag
stores each message serialized, exactly as a raw subscription delivers it, so the
nodes' own readers (`messages.*_from_cdr`) read the records' bytes.
"""
import json
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
from std_msgs.msg import Float32MultiArray, Float64MultiArray

from sim_node.scenario import ScenarioError
from snn_nav.bags.animation import FRAME_TOPICS, animate, animation_writer
from snn_nav.bags.reader import BagReadError
from snn_nav.bags.recorded import (NS_PER_S, AnalysisError, control_period_s, matched_steps,
                                   read_session, recorded_scenario, trial_states)
from snn_nav.bags.trial_rebuild import TrialRebuilder
from snn_nav.experiments.plots import plt, trajectory_figure
from snn_nav.experiments.session import percent_text, phase_metrics
from snn_nav.snn.config import SteeringConfig
from snn_nav.snn.rewards import GROUP_NAMES, MOTORS
from snn_nav.wire import messages as m

# What an analysis reads of a bag (a viewer's /trial/path alone can outweigh the rest).
ANALYSED_TOPICS = (m.SCENARIO_MAP, m.TRIAL_STATE, m.ODOM, m.TRIAL_ODOM, m.TRIAL_OUTCOME,
                   m.REWARD, m.MOTOR_RATES)


def is_robot_run(bag):
    """Whether the bag is of a robot bridge's run: its steps' poses are on /trial/odom."""
    return bool(bag.of(m.TRIAL_ODOM))


def recorded_steps(bag):
    """[(stamp_ns, messages.OdomReading, TrialEvent)] of every step, once each, in stamp order."""
    parts = m.ROBOT_RECORD_PARTS if is_robot_run(bag) else m.TRIAL_RECORD_PARTS
    return [(stamp_ns, parts['odom'], parts['event'])
            for stamp_ns, parts in matched_steps(bag, parts)]


def movement_threshold(states, override_deg=None):
    """(threshold_deg, where it came from): the override, else the one the conductor
    put in /trial/state, else (a bag recorded before it did) the presets' 1 deg."""
    if override_deg is not None:
        return override_deg, 'option'
    recorded = {state['movement_threshold_deg'] for state in states.values()
                if 'movement_threshold_deg' in state}
    if len(recorded) > 1:
        raise AnalysisError(f'{m.topic_text(m.TRIAL_STATE)} gives several movement thresholds '
                            f'{sorted(recorded)}: is this one run?')
    if recorded:
        return recorded.pop(), m.topic_text(m.TRIAL_STATE)
    return SteeringConfig.movement_threshold_deg, 'default'


def recorded_trials(steps, states, movement_threshold_deg):
    """The trial records of result.json, rebuilt from the steps and the trial states.

    A trial whose start the bag missed, or that had not ended when the recording
    stopped, is left out.
    """
    rebuilder = TrialRebuilder(control_period_s([stamp for stamp, _, _ in steps]),
                               movement_threshold_deg)
    trials = []
    for _, odom, event in steps:
        record = rebuilder.add(odom, event)
        if record is not None:
            trials.append({'phase': states.get(event.trial, {}).get('phase', 'unknown'),
                           **record})
    return trials


def labelled_series(bag, topic, labels, message_type):
    """(times_s, values[n, len(labels)]) of a labelled-array topic; None if absent."""
    messages = bag.of(topic)
    if not messages:
        return None
    times_s = np.array([msg.log_time_ns for msg in messages]) / NS_PER_S
    values = np.array([m.labelled_array_from_cdr(msg.data, labels, topic, message_type)
                       for msg in messages])
    return times_s, values


def reward_figure(series, trial_ends_s, path):
    """The 12 group rewards over sim time: one row per synapse group, red + / blue -."""
    times_s, values = series
    edges_s = np.append(times_s, times_s[-1] + (np.diff(times_s).min(initial=1.0) or 1.0))
    limit = float(np.abs(values).max()) or 1.0
    figure, ax = plt.subplots(figsize=(9, 4))
    mesh = ax.pcolormesh(edges_s, np.arange(len(GROUP_NAMES) + 1), values.T, cmap='RdBu_r',
                         vmin=-limit, vmax=limit, shading='flat')
    ax.set_yticks(np.arange(len(GROUP_NAMES)) + 0.5, GROUP_NAMES, fontsize=7)
    ax.invert_yaxis()
    _mark_trial_ends(ax, trial_ends_s)
    ax.set_xlabel('sim time (s)')
    ax.set_title('reward per synapse group (/reward); dotted: trial ends', fontsize=10)
    figure.colorbar(mesh, ax=ax, label='reward')
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def _mark_trial_ends(ax, trial_ends_s):
    for end_s in trial_ends_s:
        ax.axvline(end_s, color='black', linestyle=':', linewidth=1.5)


def motor_rate_figure(series, trial_ends_s, path):
    """Left and right motor neuron firing rates over sim time."""
    times_s, values = series
    figure, ax = plt.subplots(figsize=(9, 3))
    for column, motor in enumerate(MOTORS):
        ax.step(times_s, values[:, column], where='post', linewidth=0.8, label=motor)
    _mark_trial_ends(ax, trial_ends_s)
    ax.set_xlabel('sim time (s)')
    ax.set_ylabel('rate (Hz)')
    ax.set_title('motor neuron rates (/snn/motor_rates); dotted: trial ends', fontsize=10)
    ax.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


class Analysis(NamedTuple):
    summary: dict           # summary.json
    scenario: object        # the recorded Scenario
    rewards: tuple | None   # (times_s, [n, 12]) of /reward
    motor_rates: tuple | None
    trial_ends_s: list      # sim time of each trial's last step


def analyze(bag_path, movement_threshold_deg=None):
    """The Analysis of one bag; BagReadError or AnalysisError say what is wrong with it.

    movement_threshold_deg: None counts steering movements with the bag's own threshold
    (/trial/state), or 1 deg (the presets') in a bag that lacks it; a number overrides.
    """
    bag = read_session(bag_path, ANALYSED_TOPICS)
    try:
        return _analysis(bag, movement_threshold_deg)
    except (AnalysisError, ScenarioError):
        raise
    except ValueError as error:                # a malformed message, named by its reader
        raise AnalysisError(f'bag {bag.path}: {error}') from None


def _analysis(bag, movement_threshold_deg):
    robot_run = is_robot_run(bag) and not bag.of(m.SCENARIO_MAP)
    scenario = None if robot_run else recorded_scenario(bag)
    steps, states = recorded_steps(bag), trial_states(bag)
    threshold_deg, threshold_source = movement_threshold(states, movement_threshold_deg)
    trials = recorded_trials(steps, states, threshold_deg)
    sr_learning, nmv_learning = phase_metrics(trials, 'learning')
    sr_testing, nmv_testing = phase_metrics(trials, 'testing')
    summary = {'bag': str(bag.path), 'complete': bag.complete,
               'scenario': None if scenario is None else
               scenario.number if scenario.number is not None else scenario.name,
               'movement_threshold_deg': threshold_deg,
               'movement_threshold_source': threshold_source,
               'trials_planned': max((state['trials'] for state in states.values()),
                                     default=None),
               'sr_learning': sr_learning, 'sr_testing': sr_testing,
               'nmv_learning': nmv_learning, 'nmv_testing': nmv_testing, 'trials': trials}
    return Analysis(summary, scenario,
                    labelled_series(bag, m.REWARD, GROUP_NAMES, Float64MultiArray),
                    labelled_series(bag, m.MOTOR_RATES, MOTORS, Float32MultiArray),
                    [stamp / NS_PER_S for stamp, _, event in steps if event.outcome != 'running'])


def write_figures(analysis, out, bag_name):
    """trajectories.png, and rewards.png / motor_rates.png where the bag has them."""
    summary, scenario = analysis.summary, analysis.scenario
    written = [out / 'trajectories.png']
    trajectory_figure(scenario, summary['trials'], written[-1],
                      f'{where(scenario)}: {len(summary["trials"])} trials from {bag_name}')
    if analysis.rewards is not None:
        written.append(out / 'rewards.png')
        reward_figure(analysis.rewards, analysis.trial_ends_s, written[-1])
    if analysis.motor_rates is not None:
        written.append(out / 'motor_rates.png')
        motor_rate_figure(analysis.motor_rates, analysis.trial_ends_s, written[-1])
    return written


def where(scenario):
    """Where a run's trials took place, for people."""
    return scenario.name if scenario is not None else 'a robot (frame odom)'


def _number(value):
    return 'n/a' if value is None else f'{value:.2f}'


def cli_analyze(args):
    """`snn-nav analyze BAG [--out DIR] [--animate FILE]`: summary.json and figures in
    DIR, and the run as a moving picture."""
    try:
        writer = animation_writer(args.animate, args.stride, args.fps) if args.animate else None
        analysis = analyze(args.bag, args.movement_threshold_deg)
    except (BagReadError, ValueError) as error:     # AnalysisError, ScenarioError too
        print(f'snn-nav analyze: {error}', file=sys.stderr)
        return 2
    summary, scenario, out = analysis.summary, analysis.scenario, Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / 'summary.json').write_text(json.dumps(summary))
        written = [out / 'summary.json', *write_figures(analysis, out, Path(args.bag).name)]
    except OSError as error:
        print(f'snn-nav analyze: --out {out}: {error.strerror}', file=sys.stderr)
        return 2
    if writer is not None:
        try:
            animate(read_session(args.bag, FRAME_TOPICS), args.animate, writer, args.stride)
        except AnalysisError as error:
            print(f'snn-nav analyze: {error}', file=sys.stderr)
            return 2
        except OSError as error:
            print(f'snn-nav analyze: --animate {args.animate}: {error.strerror}',
                  file=sys.stderr)
            return 2
        written.append(Path(args.animate))
    if not summary['complete']:
        print(f'note: {args.bag} has no summary (the recording was cut short); analysed '
              f'every message it keeps. Other MCAP tools need it whole: snn-nav recover '
              f'{args.bag} {Path(args.bag).with_suffix(".recovered.mcap")}')
    if summary['movement_threshold_source'] == 'default':
        print(f'note: {args.bag} does not record its movement threshold (its /trial/state '
              f'predates it): N_mv counts |theta| > {summary["movement_threshold_deg"]} deg '
              '(--movement-threshold-deg to change)')
    if summary['trials_planned'] not in (None, len(summary['trials'])):
        print(f'note: the bag holds {len(summary["trials"])} of the run\'s '
              f'{summary["trials_planned"]} trials')
    phases = [t['phase'] for t in summary['trials']]
    print(f'{len(phases)} trials ({phases.count("learning")} learning, '
          f'{phases.count("testing")} testing) in {where(scenario)}')
    print(f'SR learning {percent_text(summary["sr_learning"])}, testing '
          f'{percent_text(summary["sr_testing"])}; '
          f'N_mv learning {_number(summary["nmv_learning"])}, '
          f'testing {_number(summary["nmv_testing"])}')
    print('wrote ' + ', '.join(str(path) for path in written))
    return 0

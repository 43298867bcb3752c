"""`snn-nav analyze BAG`: a recorded run's trials, SR, N_mv and figures, from the bag alone.

The bag holds everything needed: the scenario (latched /scenario/map), every step's
pose (/odom) and trial event (/trial/outcome: trial, step, outcome), the conductor's
latched /trial/state (phase and trial index), the rewards and the motor rates. Trials
are rebuilt as the conductor builds them over ROS: steps matched by stamp (the copies
the sim republishes for late joiners dropped), the path from the poses, a steering
movement for every step whose steering angle exceeds the learner's threshold. So
`summary.json` equals the run's own result.json in `sr_learning`, `sr_testing`,
`nmv_learning`, `nmv_testing` and `trials`.

Reading and decoding need no ROS graph: the bag's own schemas decode it (see
`bag_reader`); the wire format (topic names, message -> value conversions) is the one
written in `snn_nav.nodes.messages`.
"""
import json
import sys
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from sim_node.scenario import ScenarioError, load_scenario, shipped_scenarios
from snn_nav.bag_reader import BagReadError, read_bag
from snn_nav.config import SteeringConfig
from snn_nav.experiment import phase_metrics, trial_record
from snn_nav.lockstep import StepAssembler
from snn_nav.nodes import messages as m
from snn_nav.plots import plt, trajectory_figure
from snn_nav.rewards import GROUP_KINDS, GROUP_NAMES, MOTORS

NS_PER_S = 1e9


class AnalysisError(ValueError):
    """The bag lacks what an analysis needs; the message says what and why."""


def scenario_from_map(text):
    """The Scenario whose YAML the sim latched; a shipped one keeps its number."""
    for name in shipped_scenarios():
        if (resources.files('sim_node') / 'scenarios' / f'{name}.yaml').read_text() == text:
            return load_scenario(name)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / 'recorded_scenario.yaml'
        path.write_text(text)
        return load_scenario(str(path))


def recorded_steps(bag):
    """[(stamp_ns, odom, TrialEvent)] of every step, once each, in stamp order."""
    assembler = StepAssembler(('odom', 'event'))
    steps = []
    for message in bag.messages:
        if message.topic not in (m.ODOM, m.TRIAL_OUTCOME):
            continue
        decoded = bag.decode(message)
        part = 'odom' if message.topic == m.ODOM else 'event'
        for stamp_ns, parts in assembler.add(part, decoded, m.stamp_ns(decoded.header.stamp)):
            steps.append((stamp_ns, parts['odom'], m.trial_event_from_message(parts['event'])))
    return steps


def control_period_s(steps):
    """The sim time of one step: consecutive steps are stamped one period apart."""
    stamps = np.array([stamp for stamp, _, _ in steps], dtype=np.int64)
    gaps = np.diff(stamps)
    return float(gaps[gaps > 0].min()) / NS_PER_S if (gaps > 0).any() else None


def trial_states(bag):
    """{trial index: the conductor's state dict for it}, from /trial/state."""
    return {state['trial']: state for state in
            (m.trial_state_from_message(bag.decode(msg)) for msg in bag.of(m.TRIAL_STATE))}


def recorded_trials(steps, states, movement_threshold_deg):
    """The trial records of result.json, rebuilt from the steps and the trial states.

    A trial counts from its step 0 to the step whose outcome ends it; a trial whose
    start the bag missed, or that had not ended when the recording stopped, is left out.
    """
    period_s = control_period_s(steps)
    trials, current = [], {}
    for _, odom, event in steps:
        if event.step == 0:
            current[event.trial] = {'path': [], 'steering_moves': 0}
        elif event.trial not in current:
            continue
        else:
            theta_deg = m.theta_from_angular_z(odom.twist.twist.angular.z, period_s)
            current[event.trial]['steering_moves'] += abs(theta_deg) > movement_threshold_deg
        current[event.trial]['path'].append(m.position_px(odom))
        if event.outcome != 'running':
            record = current.pop(event.trial)
            phase = states.get(event.trial, {}).get('phase', 'unknown')
            trials.append({'phase': phase, **trial_record(
                event.outcome, event.step, record['steering_moves'], record['path'])})
    return trials


def labelled_series(bag, topic, labels):
    """(times_s, values[n, len(labels)]) of a labelled-array topic; None if absent."""
    messages = bag.of(topic)
    if not messages:
        return None
    times_s = np.array([msg.log_time_ns for msg in messages]) / NS_PER_S
    values = np.array([m.array_from_labelled(bag.decode(msg), labels) for msg in messages])
    return times_s, values


def reward_figure(series, path):
    """The 12 group rewards over sim time, one panel per motor."""
    times_s, values = series
    figure, axes = plt.subplots(len(MOTORS), 1, figsize=(8, 5), sharex=True)
    for ax, motor in zip(axes, MOTORS):
        for kind in GROUP_KINDS:
            column = GROUP_NAMES.index(f'{motor}/{kind}')
            ax.step(times_s, values[:, column], where='post', linewidth=0.8, label=kind)
        ax.set_ylabel(f'{motor} motor reward')
        ax.axhline(0.0, color='grey', linewidth=0.5)
    axes[0].legend(fontsize=7, ncol=3, loc='upper right')
    axes[-1].set_xlabel('sim time (s)')
    axes[0].set_title('reward per synapse group (/reward)', fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def motor_rate_figure(series, path):
    """Left and right motor neuron firing rates over sim time."""
    times_s, values = series
    figure, ax = plt.subplots(figsize=(8, 3))
    for column, motor in enumerate(MOTORS):
        ax.step(times_s, values[:, column], where='post', linewidth=0.8, label=motor)
    ax.set_xlabel('sim time (s)')
    ax.set_ylabel('rate (Hz)')
    ax.set_title('motor neuron rates (/snn/motor_rates)', fontsize=10)
    ax.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def analyze(bag_path, movement_threshold_deg=None):
    """(summary dict, bag, scenario, reward series, motor rate series) of one bag."""
    bag = read_bag(bag_path)
    maps = bag.of(m.SCENARIO_MAP)
    if not maps:
        raise AnalysisError(f'bag {bag.path} has no {m.SCENARIO_MAP} message (the sim '
                            'latches it: was the recorder subscribed to every topic?)')
    scenario = scenario_from_map(bag.decode(maps[-1]).data)
    states = trial_states(bag)
    if movement_threshold_deg is None:
        movement_threshold_deg = SteeringConfig.movement_threshold_deg
    trials = recorded_trials(recorded_steps(bag), states, movement_threshold_deg)
    sr_learning, nmv_learning = phase_metrics(trials, 'learning')
    sr_testing, nmv_testing = phase_metrics(trials, 'testing')
    summary = {'bag': str(bag.path), 'complete': bag.complete,
               'scenario': scenario.number if scenario.number is not None else scenario.name,
               'movement_threshold_deg': movement_threshold_deg,
               'sr_learning': sr_learning, 'sr_testing': sr_testing,
               'nmv_learning': nmv_learning, 'nmv_testing': nmv_testing, 'trials': trials}
    return (summary, scenario, labelled_series(bag, m.REWARD, GROUP_NAMES),
            labelled_series(bag, m.MOTOR_RATES, MOTORS))


def _percent(fraction):
    return 'n/a' if fraction is None else f'{100 * fraction:.0f}%'


def _number(value):
    return 'n/a' if value is None else f'{value:.2f}'


def cli_analyze(args):
    """`snn-nav analyze BAG [--out DIR]`: summary.json and figures in DIR."""
    try:
        summary, scenario, rewards, rates = analyze(args.bag, args.movement_threshold_deg)
    except (BagReadError, AnalysisError, ScenarioError) as error:
        print(f'snn-nav analyze: {error}', file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / 'summary.json').write_text(json.dumps(summary))
        written = [out / 'summary.json', out / 'trajectories.png']
        trajectory_figure(scenario, summary['trials'], written[-1],
                          f'{scenario.name}: {len(summary["trials"])} trials from {args.bag}')
        if rewards is not None:
            written.append(out / 'rewards.png')
            reward_figure(rewards, written[-1])
        if rates is not None:
            written.append(out / 'motor_rates.png')
            motor_rate_figure(rates, written[-1])
    except OSError as error:
        print(f'snn-nav analyze: --out {out}: {error.strerror}', file=sys.stderr)
        return 2
    if not summary['complete']:
        print(f'note: {args.bag} has no summary (the recording was cut short); '
              'analysed every message it keeps')
    phases = [t['phase'] for t in summary['trials']]
    print(f'{len(phases)} trials ({phases.count("learning")} learning, '
          f'{phases.count("testing")} testing) in {scenario.name}')
    print(f'SR learning {_percent(summary["sr_learning"])}, testing '
          f'{_percent(summary["sr_testing"])}; N_mv learning {_number(summary["nmv_learning"])}'
          f', testing {_number(summary["nmv_testing"])}')
    print('wrote ' + ', '.join(str(path) for path in written))
    return 0

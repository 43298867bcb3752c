"""Figures, headless (matplotlib's Agg backend): one function per kind of figure.

Scenario maps and trajectories follow the paper's Figs. 9-14: arena walls, grey
obstacles, the red target, the start circles dashed.
"""
import json
import sys

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
from matplotlib import patches  # noqa: E402

from sim_node.scenario import Circle, ScenarioError, load_scenario  # noqa: E402

PHASE_COLOURS = {'learning': 'tab:orange', 'testing': 'tab:blue'}
OUTCOME_MARKERS = {'collision': 'x', 'arrival': 'o', 'timeout': 's'}


def draw_scenario(ax, scenario):
    """Walls, obstacles, target and start circles of a scenario, in px, y up."""
    ax.add_patch(patches.Rectangle((0, 0), scenario.width_px, scenario.height_px,
                                   fill=False, edgecolor='black', linewidth=3))
    for obstacle in scenario.obstacles:
        if isinstance(obstacle, Circle):
            patch = patches.Circle(obstacle.center_px, obstacle.radius_px)
        else:
            patch = patches.Polygon(obstacle.vertices_px, closed=True)
        patch.set(facecolor='0.55', edgecolor='0.3')
        ax.add_patch(patch)
    ax.add_patch(patches.Polygon(scenario.target.vertices_px, closed=True,
                                 facecolor='red', edgecolor='darkred', label='target'))
    for index, circle in enumerate(scenario.start_circles):
        ax.add_patch(patches.Circle((circle.x_px, circle.y_px), circle.radius_px, fill=False,
                                    edgecolor='blue', linestyle='--', linewidth=1.5,
                                    label='start circle' if index == 0 else None))
    ax.set_xlim(-10, scenario.width_px + 10)
    ax.set_ylim(-10, scenario.height_px + 10)
    ax.set_aspect('equal')
    ax.set_xlabel('x (px = cm)')
    ax.set_ylabel('y (px = cm)')
    ax.set_title(scenario.name)


def draw_trajectories(ax, trials):
    """Each trial's path (a list of [x_px, y_px]) coloured by phase, its end by outcome.

    trials: the `trials` list of a result.json ({phase, outcome, path, ...}).
    """
    labelled = set()
    for trial in trials:
        path = trial['path']
        if not path:
            continue
        xs, ys = zip(*path)
        colour = PHASE_COLOURS.get(trial['phase'], 'tab:gray')
        label = None if trial['phase'] in labelled else f"{trial['phase']} trials"
        labelled.add(trial['phase'])
        ax.plot(xs, ys, color=colour, linewidth=1.0, alpha=0.8, label=label)
        ax.plot(xs[-1], ys[-1], linestyle='none', color=colour,
                marker=OUTCOME_MARKERS.get(trial['outcome'], '.'), markersize=5)


def cli_scenario_show(args):
    """`snn-nav scenario show NAME --out FILE.png [--run result.json]`."""
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as error:
        print(f'snn-nav scenario show: {error}', file=sys.stderr)
        return 2
    trials = []
    if args.run:
        try:
            with open(args.run) as file:
                trials = json.load(file)['trials']
        except (OSError, ValueError, KeyError, TypeError) as error:
            print(f'snn-nav scenario show: --run {args.run}: not a readable result.json with '
                  f'a "trials" list ({error!r})', file=sys.stderr)
            return 2
    figure, ax = plt.subplots(figsize=(8, 6.4))
    draw_scenario(ax, scenario)
    draw_trajectories(ax, trials)
    ax.legend(loc='upper right', fontsize=8, framealpha=0.9)
    figure.tight_layout()
    try:
        figure.savefig(args.out, dpi=100)
    except OSError as error:
        print(f'snn-nav scenario show: --out {args.out}: {error}', file=sys.stderr)
        return 2
    finally:
        plt.close(figure)
    print(f'wrote {args.out}')
    return 0


# Experiment figures (experiments.session): trajectories, learning curves, weight histograms.

OUTCOME_COLOURS = {'arrival': 'tab:green', 'collision': 'tab:red', 'timeout': 'tab:orange'}


def trajectory_figure(scenario, trials, path, title):
    """The map with some trials' paths (as the paper's Figs. 9-14), to a PNG."""
    figure, ax = plt.subplots(figsize=(6.4, 5.2))
    draw_scenario(ax, scenario)
    draw_trajectories(ax, trials)
    ax.set_title(title, fontsize=10)
    ax.legend(loc='upper right', fontsize=7, framealpha=0.9)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def learning_curve(result, path):
    """Each trial's outcome and the running success rate, learning then testing."""
    trials = result['trials']
    success = [float(trial['outcome'] == 'arrival') for trial in trials]
    window = max(5, len(trials) // 50)
    running = [sum(success[max(0, i + 1 - window):i + 1]) / min(i + 1, window)
               for i in range(len(success))]
    figure, ax = plt.subplots(figsize=(7, 3.2))
    for outcome, colour in OUTCOME_COLOURS.items():
        index = [i for i, trial in enumerate(trials) if trial['outcome'] == outcome]
        ax.scatter(index, [success[i] for i in index], s=8, color=colour, label=outcome)
    ax.plot(running, color='black', label=f'success rate (last {window} trials)')
    n_learn = sum(trial['phase'] == 'learning' for trial in trials)
    ax.axvline(n_learn - 0.5, color='grey', linestyle='--')
    ax.text(n_learn, 0.5, ' testing', color='grey')
    ax.set_xlabel('trial')
    ax.set_ylabel('success')
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f'{result["method"]}, scenario {result["scenario"]}, seed {result["seed"]}',
                 fontsize=10)
    ax.legend(loc='center left', fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def weight_histograms(before, after, path, title):
    """Weights per synapse group before and after learning, one row per motor.

    before, after: {'{motor}/{kind}': signed weights in mV} (SNNAgent.weight_groups).
    """
    motors = list(dict.fromkeys(group.split('/')[0] for group in before))
    kinds = list(dict.fromkeys(group.split('/')[1] for group in before))
    figure, axes = plt.subplots(len(motors), len(kinds), figsize=(2.6 * len(kinds),
                                                                  2.3 * len(motors)),
                                squeeze=False)
    for row, motor in enumerate(motors):
        for column, kind in enumerate(kinds):
            ax, group = axes[row][column], f'{motor}/{kind}'
            low = float(min(before[group].min(), after[group].min()))
            high = float(max(before[group].max(), after[group].max()))
            span = (low, high) if high > low else (low - 0.5, low + 0.5)
            ax.hist(before[group].ravel(), bins=40, range=span, alpha=0.5, label='before')
            ax.hist(after[group].ravel(), bins=40, range=span, alpha=0.5, label='after')
            ax.set_title(group, fontsize=8)
            ax.tick_params(labelsize=7)
        axes[row][0].set_ylabel('synapses', fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel('w (mV)', fontsize=8)
    axes[0][0].legend(fontsize=7)
    figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)

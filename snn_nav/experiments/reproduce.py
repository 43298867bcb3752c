"""The paper's comparison (Tables III-V) over many seeds, and its ablations.

Every (method, scenario, seed) is one session with the paper's trial counts; the
summary gives, per method and scenario, the mean over seeds and its 95% t-interval,
beside the paper's single-seed number.
"""
import json
import sys
import time
from pathlib import Path

from sim_node.scenario import load_scenario
from snn_nav.experiments import stats, sweep

# model.md section 9's table: (SR-learning %, SR-testing %, N_mv) per method and scenario number.
PAPER = {
    ('Q', 1): (4.05, 10, 62), ('Q', 2): (4.05, 0, 75), ('Q', 3): (2.05, 0, 72),
    ('S1', 1): (45, 70, 50), ('S1', 2): (75, 45, 67), ('S1', 3): (20, 75, 61),
    ('S2', 1): (65, 95, 49), ('S2', 2): (50, 85, 65), ('S2', 3): (40, 90, 57),
    ('S3', 1): (55, 90, 45), ('S3', 2): (55, 55, 64), ('S3', 3): (60, 65, 56),
    ('S4', 1): (70, 100, 46), ('S4', 2): (40, 90, 62), ('S4', 3): (45, 90, 54),
}
METHOD_LABELS = {'Q': 'Q-learning', 'S1': 'S1: A-RM', 'S2': 'S2: M-RM',
                 'S3': 'S3: A-RM, E+I hidden', 'S4': 'S4: M-RM, E+I hidden'}
# --quick: a smoke-sized grid (two seeds, a few trials) that still runs every code path.
QUICK = {'seeds': 2, 'n_learn': 2, 'n_test': 1}
# Ablations: (label, method, overrides) variants of S3 (A rule) and S4 (M rule).
ABLATIONS = {
    'routing': [(f'{method} routing={routing}', method, {'reward': {'routing': routing}})
                for method in ('S3', 'S4') for routing in ('fine', 'global')],
    'k': [(f'{method} k={k}', method, {'reward': {'k': k}})
          for method in ('S3', 'S4') for k in (0.0, 0.3, 0.8, 1.3, 1.8)],
}
SUMMARY_KEYS = ('sr_learning', 'sr_testing', 'nmv_learning', 'nmv_testing')


def grid(methods, scenarios, seeds, ablation=None, n_learn=None, n_test=None):
    """(variant label, spec) for every run: the methods, or an ablation's variants."""
    variants = (ABLATIONS[ablation] if ablation
                else [(method, method, None) for method in methods])
    return [(label, {'method': method, 'scenario': scenario, 'seed': seed,
                     'n_learn': n_learn, 'n_test': n_test, 'overrides': overrides,
                     'progress': False})
            for label, method, overrides in variants
            for scenario in scenarios for seed in seeds]


def summarise(labels, results):
    """One row per (variant, scenario): means and 95% CIs over its seeds."""
    rows = {}
    for label, result in zip(labels, results):
        rows.setdefault((label, str(result['scenario'])), []).append(result)
    summary = []
    for (label, _), runs in rows.items():
        row = {'method': runs[0]['method'], 'scenario': runs[0]['scenario'],
               'seeds': len(runs)}
        if label != row['method']:
            row['variant'] = label
        for key in SUMMARY_KEYS:
            values = [run[key] for run in runs if run[key] is not None]
            mean, ci95 = stats.mean_ci95(values) if values else (None, (None, None))
            if values and key.startswith('sr_'):      # a rate cannot leave [0, 1]
                ci95 = (max(ci95[0], 0.0), min(ci95[1], 1.0))
            row[key], row[f'{key}_ci95'] = mean, list(ci95)
        summary.append(row)
    return summary


def _cell(mean, ci95, percent):
    if mean is None:
        return 'n/a'
    scale, unit = (100.0, '%') if percent else (1.0, '')
    return f'{mean * scale:.0f}{unit} [{ci95[0] * scale:.0f}, {ci95[1] * scale:.0f}]'


def table_markdown(summary, command, wall_s):
    """The summary as one Markdown table per scenario, the paper's numbers beside ours."""
    lines = [f'Command: `{command}`  ', f'Wall time: {wall_s:.0f} s', '',
             'Means over seeds with 95% t-intervals (SR intervals clipped to [0, 100%]); '
             '(paper) is the paper\'s single run. '
             'N_mv is per trial in the testing phase (the paper took Q-learning\'s from '
             'learning: N_mv learn).', '']
    for scenario in dict.fromkeys(row['scenario'] for row in summary):
        lines += [f'### Scenario {scenario}', '',
                  '| method | seeds | SR-learn | (paper) | SR-test | (paper) | N_mv test | '
                  '(paper) | N_mv learn |', '|---|---|---|---|---|---|---|---|---|']
        for row in (r for r in summary if r['scenario'] == scenario):
            paper = None if 'variant' in row else PAPER.get((row['method'], scenario))
            paper_cells = ([f'{paper[0]}%', f'{paper[1]}%', f'{paper[2]}'] if paper
                           else ['-', '-', '-'])
            label = row.get('variant', METHOD_LABELS[row['method']])
            lines.append(
                f'| {label} | {row["seeds"]} '
                f'| {_cell(row["sr_learning"], row["sr_learning_ci95"], True)} | {paper_cells[0]} '
                f'| {_cell(row["sr_testing"], row["sr_testing_ci95"], True)} | {paper_cells[1]} '
                f'| {_cell(row["nmv_testing"], row["nmv_testing_ci95"], False)} | {paper_cells[2]} '
                f'| {_cell(row["nmv_learning"], row["nmv_learning_ci95"], False)} |')
        lines.append('')
    return '\n'.join(lines)


def _scenario_key(spec):
    """An integer for '1'..'3' (as result.json has it), else the spec as given."""
    return int(spec) if str(spec).isdigit() else spec


def reproduce(methods, scenarios, seeds, out_dir, workers=2, scheduler=None, quick=False,
              figures=False, ablation=None, command='snn-nav reproduce'):
    """Run the grid, write results.json and table.md to out_dir, return the summary."""
    for scenario in scenarios:          # a bad name fails here, before any run starts
        load_scenario(str(scenario))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    sizes = {'n_learn': QUICK['n_learn'], 'n_test': QUICK['n_test']} if quick else {}
    seeds = list(seeds)[:QUICK['seeds']] if quick else list(seeds)
    runs = grid(methods, [_scenario_key(s) for s in scenarios], seeds, ablation, **sizes)
    specs = [spec for _, spec in runs]
    if figures:
        for spec in specs:
            spec['out_dir'] = str(out_dir / 'runs' / _run_name(spec))
            spec['figures'] = True
    start = time.perf_counter()
    results = sweep.run_many(specs, workers=workers, scheduler=scheduler, progress=True)
    wall_s = time.perf_counter() - start
    summary = summarise([label for label, _ in runs], results)
    per_seed = [dict({key: value for key, value in result.items() if key != 'trials'},
                     variant=label) for (label, _), result in zip(runs, results)]
    document = {'command': command, 'wall_s': wall_s, 'workers': workers,
                'summary': summary, 'runs': per_seed}
    (out_dir / 'results.json').write_text(json.dumps(document, indent=1))
    (out_dir / 'table.md').write_text(table_markdown(summary, command, wall_s))
    return summary


def _run_name(spec):
    scenario = Path(str(spec['scenario'])).stem
    return f'{spec["method"]}_scenario{scenario}_seed{spec["seed"]}'


def cli_reproduce(args):
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    command = ('snn-nav reproduce ' + ' '.join(
        [f'--seeds {args.seeds}', f'--first-seed {args.first_seed}',
         f'--workers {args.workers}']
        + ([] if args.ablation else ['--methods ' + ' '.join(args.methods)])
        + ['--scenarios ' + ' '.join(args.scenarios), f'--out {args.out}']
        + (['--quick'] if args.quick else []) + (['--figures'] if args.figures else [])
        + ([f'--ablation {args.ablation}'] if args.ablation else [])))
    try:
        reproduce(args.methods, args.scenarios, seeds, args.out, workers=args.workers,
                  scheduler=args.scheduler, quick=args.quick, figures=args.figures,
                  ablation=args.ablation, command=command)
    except (sweep.SweepError, ValueError) as error:   # a bad scenario or worker count,
        # an unreachable scheduler, or a run that failed
        print(f'snn-nav reproduce: {error}', file=sys.stderr)
        return 2
    print((Path(args.out) / 'table.md').read_text())
    return 0

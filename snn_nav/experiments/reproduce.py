"""The paper's comparison (Tables III-V) over many seeds, and its ablations.

Every (method, scenario, seed) is one session with the paper's trial counts; the
summary gives, per method and scenario, the mean over seeds and its 95% t-interval,
beside the paper's single-seed number, and the spread over seeds; a group of rooms
(doorway:0-19, a named set) is summarised as a whole too, a seed's value being its
mean over the group's rooms. The paper's methods
(faithful rows) and the extended presets (model.md section 10) are reported apart, the
paper's ordering checked on each kind. Every trained agent is probed
(`experiments.probe`): the table says which share of seeds learned each reflex. Each
session is kept in OUT/sessions as it finishes (`session_store`), so a run stopped
early resumes when the same command runs again.
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

from sim_node.motion import arc_spec
from sim_node.rooms import names as room_names
from sim_node.scan_sectors import SECTOR_WIDTH_DEG, check_sector_width
from sim_node.scenario import load_scenario
from sim_node.sensors import DEFAULT_SCAN_BEAMS, DEFAULT_SENSOR, check_sensing
from snn_nav.experiments import stats, sweep
from snn_nav.experiments.probe import PATTERNS, by_pattern, target_side_difference_deg
from snn_nav.experiments.session_store import SessionStore
from snn_nav.snn import config
from snn_nav.snn.config import EXTENDED_METHODS

# model.md section 9's table: (SR-learning %, SR-testing %, N_mv) per method and scenario number.
PAPER = {
    ('Q', 1): (4.05, 10, 62), ('Q', 2): (4.05, 0, 75), ('Q', 3): (2.05, 0, 72),
    ('S1', 1): (45, 70, 50), ('S1', 2): (75, 45, 67), ('S1', 3): (20, 75, 61),
    ('S2', 1): (65, 95, 49), ('S2', 2): (50, 85, 65), ('S2', 3): (40, 90, 57),
    ('S3', 1): (55, 90, 45), ('S3', 2): (55, 55, 64), ('S3', 3): (60, 65, 56),
    ('S4', 1): (70, 100, 46), ('S4', 2): (40, 90, 62), ('S4', 3): (45, 90, 54),
}
METHOD_LABELS = {'Q': 'Q-learning', 'S1': 'S1: A-RM', 'S2': 'S2: M-RM',
                 'S3': 'S3: A-RM, E+I hidden', 'S4': 'S4: M-RM, E+I hidden',
                 'S3x': 'S3x: S3 + goal seeking (extended)',
                 'S4x': 'S4x: S4 + goal seeking (extended)',
                 'S4r': 'S4r: S4x + rooms with structure (extended)'}
# The paper's claims on its rows (Tables III-V), checked on the faithful and on the
# extended rows: (kind, claim, [(better, worse), ...]) by mean testing SR.
# 'beats' is strict, '>=' is not.
ORDERINGS = (
    ('faithful', 'every SNN beats Q-learning', [(m, 'Q') for m in ('S1', 'S2', 'S3', 'S4')]),
    ('faithful', 'M-RM >= A-RM (S2 >= S1, S4 >= S3)', [('S2', 'S1'), ('S4', 'S3')]),
    ('faithful', 'S4 >= every other SNN', [('S4', m) for m in ('S1', 'S2', 'S3')]),
    ('extended', 'every extended SNN beats Q-learning', [(m, 'Q') for m in EXTENDED_METHODS]),
    ('extended', 'M-RM >= A-RM (S4x >= S3x)', [('S4x', 'S3x')]),
    ('extended', 'S4x beats S4 (the extension helps)', [('S4x', 'S4')]),
)
# --quick: a smoke-sized grid (two seeds, a few trials) that still runs every code path.
QUICK = {'seeds': 2, 'n_learn': 2, 'n_test': 1}


def goal_seeking_ablation(method='S4x', base='S4', layers=('goal_seeking',)):
    """The paper's preset `base`; `base` with each departure of `method` alone (each field
    of the preset layers `layers` where `method` leaves the paper's value, its default);
    `method` with each put back to the paper's value; `method` itself: what each
    departure does alone, and what the others lose without it."""
    defaults = config.to_dict(config.SNNConfig())
    extended = config.to_dict(config.snn_config(method))
    fields = list(dict.fromkeys(
        (section, name) for layer in layers
        for section, values in config.preset_layers(layer)[-1].items() for name in values
        if extended[section][name] != defaults[section][name]))
    return ([(base, base, None)]
            + [(f'{base} + {section}.{name}', base,
                {f'{section}.{name}': extended[section][name]}) for section, name in fields]
            + [(f'{method} - {section}.{name}', method,
                {f'{section}.{name}': defaults[section][name]}) for section, name in fields]
            + [(method, method, None)])


def structured_rooms_ablation(method='S4r'):
    """`method`; with each of its departures for rooms with structure (model.md sections
    10.1 and 10.3) back to the steps before it (graded -> proximity with the interval side
    rule it came with, fade_beyond_target -> fade -> silent, incoming_sum -> none); with
    all of them back (S4x's config under `method`'s name)."""
    steps_back = [('network.ultrasonic_code', 'proximity', {'reward.side_rule': 'nearest_interval'}),
                  ('network.target_near_obstacle', 'fade', {}),
                  ('network.target_near_obstacle', 'silent', {}),
                  ('plasticity.normalization', 'none', {})]
    variants = [(f'{method} with {field} {value}', method, {field: value, **with_it})
                for field, value, with_it in steps_back]
    every = {key: value for _, _, overrides in variants for key, value in overrides.items()}
    return ([(method, method, None)] + variants
            + [(f'{method} before rooms with structure', method, every)])


# Ablations: (label, method, overrides) variants of S3 (A rule) and S4 (M rule), and the
# extension's departures one by one.
ABLATIONS = {
    'routing': [(f'{method} routing={routing}', method, {'reward': {'routing': routing}})
                for method in ('S3', 'S4') for routing in ('fine', 'global')],
    'k': [(f'{method} k={k}', method, {'reward': {'k': k}})
          for method in ('S3', 'S4') for k in (0.0, 0.3, 0.8, 1.3, 1.8)],
    'goal_seeking': goal_seeking_ablation(),
    'structured_rooms': structured_rooms_ablation(),
}
SUMMARY_KEYS = ('sr_learning', 'sr_testing', 'nmv_learning', 'nmv_testing')


def sensing(sensor=DEFAULT_SENSOR, n_beams=DEFAULT_SCAN_BEAMS, sector_width_deg=SECTOR_WIDTH_DEG):
    """The spec keys of a world sensor: none for the paper's rays (their sessions, and
    the keys they are kept under, stay as they were), no width for 45-degree sectors."""
    sector_width_deg = check_sensing(sensor, sector_width_deg)
    if sensor == DEFAULT_SENSOR:
        return {}
    width = {} if sector_width_deg == SECTOR_WIDTH_DEG else {'sector_width_deg': sector_width_deg}
    return {'sensor': sensor, 'n_beams': n_beams, **width}


def grid(methods, scenarios, seeds, ablation=None, n_learn=None, n_test=None, sensor=None):
    """(variant label, spec) for every run: the methods, or an ablation's variants.
    sensor: the worlds' keys (sensing(), world_keys()), added to every spec."""
    variants = (ABLATIONS[ablation] if ablation
                else [(method, method, None) for method in methods])
    return [(label, {'method': method, 'scenario': scenario, 'seed': seed,
                     'n_learn': n_learn, 'n_test': n_test, 'overrides': overrides,
                     'progress': False, 'probe': True, **(sensor or {})})
            for label, method, overrides in variants
            for scenario in scenarios for seed in seeds]


def room_owners(groups, seeds):
    """--room-per-seed: {room: the one seed that runs it} over the groups' rooms, the
    i-th seed running the i-th room, so that doorway:0-19 over seeds 0-19 is twenty
    rooms with an agent each (a room's seed is its generator seed), not 400 sessions.
    groups: {group label: [room, ...]}; a group of another size than the seeds is a
    ValueError naming it."""
    owners = {}
    for label, rooms in groups.items():
        if len(rooms) != len(seeds):
            raise ValueError(f'--room-per-seed: {label} has {len(rooms)} rooms for '
                             f'{len(seeds)} seeds')
        owners.update(zip(rooms, seeds))
    return owners


def owned(runs, owners):
    """The (label, spec) runs whose room their seed runs (room_owners; a room of no
    group, every seed)."""
    return [(label, spec) for label, spec in runs
            if owners.get(spec['scenario'], spec['seed']) == spec['seed']]


def summarise(labels, results):
    """One row per (variant, scenario): means and 95% CIs over its seeds."""
    rows = {}
    for label, result in zip(labels, results):
        rows.setdefault((label, str(result['scenario'])), []).append(result)
    return [_row(label, runs[0]['scenario'], runs) for (label, _), runs in rows.items()]


def _row(label, scenario, runs):
    """The summary row of a variant in a scenario (or a group) from its seeds' runs."""
    row = {'method': runs[0]['method'], 'scenario': scenario, 'seeds': len(runs)}
    if label != row['method']:
        row['variant'] = label
    for key in SUMMARY_KEYS:
        values = [run[key] for run in runs if run[key] is not None]
        rate = key.startswith('sr_')
        mean, ci95 = ((stats.rate_mean_ci95 if rate else stats.mean_ci95)(values) if values
                      else (None, (None, None)))
        row[key], row[f'{key}_ci95'] = mean, list(ci95)
    testing = [run['sr_testing'] for run in runs if run['sr_testing'] is not None]
    if testing:
        row['sr_testing_seeds'] = stats.spread(testing)
    if all('probe' in run for run in runs):
        row['reflexes'] = reflex_shares([run['probe'] for run in runs])
    return row


def summarise_groups(labels, specs, results, groups):
    """One row per (variant, group) of rooms, as summarise's rows are: a seed's value is
    its mean over the group's rooms, the cell the mean over seeds with its 95%
    t-interval and the worst seed; the reflexes count every room's probe.
    groups: {group label: [room spec, ...]} (the specs of the grid)."""
    rows = []
    for group, rooms in groups.items():
        by_variant = {}
        for label, spec, result in zip(labels, specs, results):
            if spec['scenario'] in rooms:
                by_variant.setdefault(label, {}).setdefault(spec['seed'], []).append(result)
        for label, by_seed in by_variant.items():
            seeds = [{'method': runs[0]['method'],
                      **{key: _mean_or_none([run[key] for run in runs]) for key in SUMMARY_KEYS}}
                     for runs in by_seed.values()]
            row = _row(label, group, seeds)
            row['rooms'] = [str(room) for room in rooms]
            every = [run for runs in by_seed.values() for run in runs]
            if all('probe' in run for run in every):
                row['reflexes'] = reflex_shares([run['probe'] for run in every])
            rows.append(row)
    return rows


def _mean_or_none(values):
    values = [value for value in values if value is not None]
    return float(np.mean(values)) if values else None


def reflex_shares(probes):
    """Per pattern that asks for a reflex, the share of seeds that learned it, and the
    median target side difference (theta target right - target left, degrees)."""
    learned = [by_pattern(document, 'learned') for document in probes]
    shares = {pattern.name: float(np.mean([seed[pattern.name] for seed in learned]))
              for pattern in PATTERNS if pattern.wants is not None}
    return {'learned': shares, 'target_side_difference_deg_median': float(np.median(
        [target_side_difference_deg(document) for document in probes]))}


def ordering_checks(summary):
    """The paper's orderings (ORDERINGS) per scenario, where both sides were run:
    [(kind, claim, scenario, holds, what failed)]."""
    checks = []
    for scenario in dict.fromkeys(row['scenario'] for row in summary):
        sr = {row['method']: row['sr_testing'] for row in summary
              if row['scenario'] == scenario and 'variant' not in row}
        for kind, claim, pairs in ORDERINGS:
            pairs = [(a, b) for a, b in pairs if sr.get(a) is not None and sr.get(b) is not None]
            if pairs:
                strict = 'beats' in claim
                failed = [f'{a} {100 * sr[a]:.0f}% vs {b} {100 * sr[b]:.0f}%'
                          for a, b in pairs if sr[a] < sr[b] or (strict and sr[a] == sr[b])]
                checks.append((kind, claim, scenario, not failed, '; '.join(failed)))
    return checks


def _cell(mean, ci95, percent):
    if mean is None:
        return 'n/a'
    scale, unit = (100.0, '%') if percent else (1.0, '')
    return f'{mean * scale:.0f}{unit} [{ci95[0] * scale:.0f}, {ci95[1] * scale:.0f}]'


def table_markdown(summary, command, wall_s, groups=()):
    """The summary as one Markdown table per scenario, the paper's numbers beside ours;
    a group of rooms (groups: summarise_groups' rows) as one table, its rooms' testing SR
    after it, in place of a table per room."""
    grouped = {str(room) for row in groups for room in row['rooms']}
    shown = [row for row in summary if str(row['scenario']) not in grouped] + list(groups)
    lines = [f'Command: `{command}`  ', f'Wall time: {wall_s:.0f} s', '',
             'Means over seeds with 95% t-intervals (SR intervals clipped to [0, 100%]); '
             '(paper) is the paper\'s single run. '
             'N_mv is per trial in the testing phase (the paper took Q-learning\'s from '
             'learning: N_mv learn). In a group of rooms, a seed\'s value is its mean over '
             'the group\'s rooms.', '']
    for scenario in dict.fromkeys(row['scenario'] for row in shown):
        rows = [r for r in shown if r['scenario'] == scenario]
        title = (f'### Group {scenario} ({len(rows[0]["rooms"])} rooms)' if 'rooms' in rows[0]
                 else f'### Scenario {scenario}')
        lines += [title, '',
                  '| method | seeds | SR-learn | (paper) | SR-test | (paper) | SR-test per seed '
                  '(min / median / max) | N_mv test | (paper) | N_mv learn |',
                  '|---|---|---|---|---|---|---|---|---|---|']
        extended_started = False
        for row in rows:
            if 'variant' not in row and row['method'] in EXTENDED_METHODS and \
                    not extended_started:
                lines.append('| *extended, beyond the paper* | | | | | | | | | |')
                extended_started = True
            paper = None if 'variant' in row else PAPER.get((row['method'], scenario))
            paper_cells = ([f'{paper[0]}%', f'{paper[1]}%', f'{paper[2]}'] if paper
                           else ['-', '-', '-'])
            label = row.get('variant', METHOD_LABELS[row['method']])
            spread = row.get('sr_testing_seeds')
            spread_cell = (' / '.join(f'{100 * spread[k]:.0f}%' for k in ('min', 'median', 'max'))
                           if spread else 'n/a')
            lines.append(
                f'| {label} | {row["seeds"]} '
                f'| {_cell(row["sr_learning"], row["sr_learning_ci95"], True)} | {paper_cells[0]} '
                f'| {_cell(row["sr_testing"], row["sr_testing_ci95"], True)} | {paper_cells[1]} '
                f'| {spread_cell} '
                f'| {_cell(row["nmv_testing"], row["nmv_testing_ci95"], False)} | {paper_cells[2]} '
                f'| {_cell(row["nmv_learning"], row["nmv_learning_ci95"], False)} |')
        lines.append('')
        if 'rooms' in rows[0]:
            lines += group_rooms_table(summary, rows)
    lines += reflex_table(shown) + ordering_table(shown)
    return '\n'.join(lines)


def group_rooms_table(summary, group_rows):
    """Markdown: each room of a group, its testing SR per variant (mean over seeds)."""
    rooms = group_rows[0]['rooms']
    cell = {(row.get('variant', row['method']), str(row['scenario'])): row['sr_testing']
            for row in summary}
    lines = ['Testing SR in each room (mean over seeds):', '',
             '| method | ' + ' | '.join(Path(room).stem for room in rooms) + ' |',
             '|---|' + '---|' * len(rooms)]
    for row in group_rows:
        label = row.get('variant', row['method'])
        lines.append(f'| {label} | ' + ' | '.join(
            'n/a' if cell.get((label, room)) is None else f'{100 * cell[(label, room)]:.0f}%'
            for room in rooms) + ' |')
    return lines + ['']


def reflex_table(summary):
    """Markdown: per method and scenario, the share of seeds that learned each reflex."""
    rows = [row for row in summary if 'reflexes' in row]
    if not rows:
        return []
    names = list(rows[0]['reflexes']['learned'])
    lines = ['### Reflexes learned (share of seeds; `snn-nav probe`)', '',
             'A reflex is learned when the probe\'s theta has the sign its pattern asks for '
             'and |theta| > 10 degrees; "R - L" is the median over seeds of theta with the '
             'target on the right minus on the left, within d_tar.', '',
             '| method | scenario | ' + ' | '.join(names) + ' | R - L |',
             '|---|---|' + '---|' * (len(names) + 1)]
    for row in rows:
        shares = row['reflexes']['learned']
        label = row.get('variant', row['method'])
        lines.append(f'| {label} | {row["scenario"]} | '
                     + ' | '.join(f'{100 * shares[name]:.0f}%' for name in names)
                     + f' | {row["reflexes"]["target_side_difference_deg_median"]:+.0f} |')
    return lines + ['']


def ordering_table(summary):
    """Markdown: the paper's orderings, checked on the faithful and the extended rows."""
    checks = ordering_checks(summary)
    if not checks:
        return []
    lines = ['### The paper\'s ordering (mean testing SR)', '',
             '| rows | claim | scenario | holds | where not |', '|---|---|---|---|---|']
    lines += [f'| {kind} | {claim} | {scenario} | {"yes" if holds else "no"} | {failed} |'
              for kind, claim, scenario, holds, failed in checks]
    return lines + ['']


def _scenario_key(spec):
    """An integer for '1'..'3' (as result.json has it), else the spec as given."""
    return int(spec) if str(spec).isdigit() else spec


def reproduce(methods, scenarios, seeds, out_dir, workers=2, scheduler=None, quick=False,
              figures=False, ablation=None, command='snn-nav reproduce', fresh=False,
              sensor=None, room_per_seed=False):
    """Run the grid, write results.json and table.md to out_dir, return the summary.

    A group of rooms or a named set among the scenarios (doorway:0-19, mix) stands for
    its rooms, and is summarised as a group too (summarise_groups: results.json's
    'groups'); with room_per_seed, a group's i-th room is run by the i-th seed only
    (room_owners). Sessions kept in out_dir/sessions by an earlier call are reused, unless
    `fresh`.
    """
    groups = {room_names.group_label(spec): [_scenario_key(room) for room in
                                             room_names.expand(spec)]
              for spec in map(str, scenarios) if room_names.is_group(spec)}
    rooms = list(dict.fromkeys(room for spec in map(str, scenarios)
                               for room in room_names.expand(spec)))
    for scenario in rooms:              # a bad name fails here, before any run starts
        load_scenario(scenario)
    sizes = {'n_learn': QUICK['n_learn'], 'n_test': QUICK['n_test']} if quick else {}
    seeds = list(seeds)[:QUICK['seeds']] if quick else list(seeds)
    runs = grid(methods, [_scenario_key(s) for s in rooms], seeds, ablation,
                sensor=sensor, **sizes)
    if room_per_seed:
        runs = owned(runs, room_owners(groups, seeds))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = [spec for _, spec in runs]
    if figures:
        for spec in specs:
            spec['out_dir'] = str(out_dir / 'runs' / _run_name(spec))
            spec['figures'] = True
    start = time.perf_counter()
    results = sweep.run_many(specs, workers=workers, scheduler=scheduler, progress=True,
                             store=SessionStore(out_dir / 'sessions'), fresh=fresh)
    wall_s = time.perf_counter() - start
    labels = [label for label, _ in runs]
    summary = summarise(labels, results)
    group_rows = summarise_groups(labels, specs, results, groups)
    per_seed = [dict({key: value for key, value in result.items() if key != 'trials'},
                     variant=label) for (label, _), result in zip(runs, results)]
    document = {'command': command, 'wall_s': wall_s, 'workers': workers,
                'summary': summary, 'runs': per_seed}
    if group_rows:
        document['groups'] = group_rows
    (out_dir / 'results.json').write_text(json.dumps(document, indent=1))
    (out_dir / 'table.md').write_text(table_markdown(summary, command, wall_s, group_rows))
    write_spread_figures(per_seed, [_panel(spec, groups) for spec in specs], out_dir)
    return summary


def _panel(spec, groups):
    """The figure panel of a run: 'group G' for a room of group G, else 'scenario S'."""
    group = next((label for label, rooms in groups.items() if spec['scenario'] in rooms), None)
    return f'scenario {spec["scenario"]}' if group is None else f'group {group}'


def write_spread_figures(per_seed, panels, out_dir):
    """Per panel (a scenario, or a group of rooms: _panel): every run's probe
    (probe_spread_scenarioS.png, probe_spread_groupG.png) and every seed's testing SR
    (sr_spread.png; in a group, the seed's mean over its rooms), one colour per method
    or variant."""
    from snn_nav.experiments import plots
    by_panel = {}
    for run, panel in zip(per_seed, panels):
        by_panel.setdefault(panel, {}).setdefault(run['variant'], []).append(run)
    seeds_sr = {}
    for panel, variants in by_panel.items():
        kind, _, name = panel.partition(' ')
        file_name = (f'scenario{Path(name).stem}' if kind == 'scenario'
                     else f'group_{name.replace(" ", "_")}')
        plots.probe_spread({variant: [run['probe'] for run in runs]
                            for variant, runs in variants.items()},
                           out_dir / f'probe_spread_{file_name}.png',
                           f'{panel}: each seed\'s reflexes after learning')
        seeds_sr[panel] = {variant: [{'sr_testing': _mean_or_none(
            [run['sr_testing'] for run in runs if run['seed'] == seed])}
            for seed in dict.fromkeys(run['seed'] for run in runs)]
            for variant, runs in variants.items()}
    plots.sr_spread(seeds_sr, out_dir / 'sr_spread.png')


def _run_name(spec):
    scenario = Path(str(spec['scenario'])).stem
    return f'{spec["method"]}_scenario{scenario}_seed{spec["seed"]}'


def sensor_arguments(args):
    """The table's command line for a scan sensor (nothing for the rays) and a base's
    motion (nothing for the paper's)."""
    return (([] if args.sensor == DEFAULT_SENSOR else [
        f'--sensor {args.sensor}', f'--beams {args.beams}',
        *([] if check_sector_width(args.sector_width_deg) == SECTOR_WIDTH_DEG
          else [f'--sector-width-deg {args.sector_width_deg:g}'])])
            + [f'{option} {value}' for option, value in (
                ('--base', args.base), ('--rate-hz', args.rate_hz),
                ('--speed-m-s', args.speed_m_s)) if value is not None])


def world_keys(args):
    """The spec keys of the worlds' sensor and motion (none for the paper's)."""
    motion = arc_spec(args.base, args.rate_hz, args.speed_m_s)
    return {**sensing(args.sensor, args.beams, args.sector_width_deg),
            **({} if motion is None else {'motion': motion})}


def command_line(args, own):
    """The command a table says it came from: `snn-nav reproduce` with the options every
    table has (seeds, workers, --out, --quick, the sensor) around `own`, the table's."""
    return ' '.join(['snn-nav reproduce', f'--seeds {args.seeds}',
                     f'--first-seed {args.first_seed}', f'--workers {args.workers}', *own,
                     f'--out {args.out}'] + (['--quick'] if args.quick else [])
                    + (['--room-per-seed'] if args.room_per_seed else [])
                    + sensor_arguments(args))


def run_table(args, make_table):
    """`snn-nav reproduce`'s end, whichever table make_table() writes to OUT/table.md: 0
    with the table printed; 2 with one line for bad input, a store of other code, or a
    run that failed; 130 on Ctrl-C, saying how to resume."""
    try:
        make_table()
    except (sweep.SweepError, ValueError) as error:   # a bad scenario or worker count,
        # an unreachable or lost scheduler, or a run that failed
        print(f'snn-nav reproduce: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'snn-nav reproduce: interrupted; the finished sessions are kept in '
              f'{Path(args.out) / "sessions"}: resume with the same command'
              + (' without --fresh' if args.fresh else ''), file=sys.stderr)
        return 130
    print((Path(args.out) / 'table.md').read_text())
    return 0


def cli_reproduce(args):
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    command = command_line(
        args, ([] if args.ablation else ['--methods ' + ' '.join(args.methods)])
        + ['--scenarios ' + ' '.join(args.scenarios)]
        + (['--figures'] if args.figures else [])
        + ([f'--ablation {args.ablation}'] if args.ablation else []))
    return run_table(args, lambda: reproduce(
        args.methods, args.scenarios, seeds, args.out, workers=args.workers,
        scheduler=args.scheduler, quick=args.quick, figures=args.figures,
        ablation=args.ablation, command=command, fresh=args.fresh,
        sensor=world_keys(args), room_per_seed=args.room_per_seed))

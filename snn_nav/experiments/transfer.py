"""The transfer table (`snn-nav reproduce --transfer`): agents trained in some rooms,
tested with learning off in others, and with --learn-on N after N trials of learning
in them.

Per method, train set and seed, one session learns in the train set's rooms (taken in
turn, the paper's learning count in each; `session.room_plan`) and saves its agent;
then, per test room, a session of the same seed starts from that agent and only tests
it (`--agent`, `--learn 0`); with learn_on N, a second session per test room learns N
trials in it first (`--learn N`), then tests as many trials: its column says whether
learning on kept what the agent knew, seed by seed. A column of the table is one test room or a group of them
(doorway:0-19, a named set; sim_node.rooms.names): a seed's SR in a group is its mean
over the group's rooms. Cells
give the mean over seeds with its 95% t-interval and the worst seed. Both stages run
on the sweep's pool or Dask cluster; with Dask, OUT must be on a file system the
workers share (they read the agents from it).
"""
import json
import time
from pathlib import Path

import numpy as np

from sim_node.rooms import names
from sim_node.scenario import load_scenario
from snn_nav.experiments import reproduce, stats, sweep
from snn_nav.experiments.reproduce import QUICK
from snn_nav.experiments.session_store import SessionStore


def train_rooms(spec):
    """The rooms of a train set given as '1,2,3' (rooms, groups or sets, by comma)."""
    try:
        rooms = [room for part in spec.split(',') if part for room in names.expand(part)]
    except ValueError as error:
        raise ValueError(f'--train-rooms {spec}: {error}') from None
    if not rooms:
        raise ValueError(f'--train-rooms {spec!r}: names no room')
    for room in rooms:                 # a bad name fails here, before any run starts
        try:
            load_scenario(room)
        except ValueError as error:
            raise ValueError(f'--train-rooms {spec}: {error}') from None
    return rooms


def test_columns(specs):
    """[(column label, [room, ...])] of --test-rooms. A room (a scenario number or name,
    a generated room, a YAML path) is a column of its own; a group (doorway:0-19) or a
    named set is one column of its rooms (sim_node.rooms.names)."""
    columns = []
    for spec in specs:
        try:
            rooms = names.expand(spec)
            for room in rooms:
                load_scenario(room)
        except ValueError as error:
            raise ValueError(f'--test-rooms {spec}: {error}') from None
        if names.is_group(spec):
            columns.append((names.group_label(spec), rooms))
        else:
            columns.append((f'scenario {spec}' if spec.isdigit() else Path(spec).stem, [spec]))
    return columns


def group_columns(specs, columns):
    """{label: rooms} of the test_columns(specs) that are groups or named sets, as
    reproduce takes them (names.is_group): those --room-per-seed shares out by seed."""
    return {label: rooms for spec, (label, rooms) in zip(specs, columns)
            if names.is_group(spec)}


def training_specs(methods, train_sets, seeds, folder, n_learn=None, sensor=None):
    """One learning-only session per (method, train set, seed), its agent into folder;
    sensor: reproduce.world_keys()'s keys, in every spec."""
    return [{'method': method, 'scenario': rooms, 'seed': seed, 'n_learn': n_learn,
             'n_test': 0, 'progress': False, **(sensor or {}),
             'out_dir': str(Path(folder) / f'{method}_{"+".join(Path(r).stem for r in rooms)}'
                            f'_seed{seed}')}
            for method in methods for rooms in train_sets for seed in seeds]


# A training spec's keys that its agent's test worlds take too: the sensor and the motion.
WORLD_KEYS = ('sensor', 'n_beams', 'sector_width_deg', 'motion')


def learn_on_label(label, n_learn):
    """The column of a test column's agents after n_learn trials of learning in it."""
    return f'{label}, +{n_learn} learning'


def testing_specs(training, columns, n_test=None, learn_on=None):
    """(column label, spec) per trained agent and test room: learning off, the agent's
    seed; with learn_on, also one that learns learn_on trials first (learn_on_label)."""
    stages = [(0, None)] + ([] if learn_on is None else [(learn_on, learn_on)])
    return [(label if learned is None else learn_on_label(label, learned),
             {'method': spec['method'], 'scenario': room, 'seed': spec['seed'],
              'n_learn': n_learn, 'n_test': n_test, 'progress': False,
              **{key: spec[key] for key in WORLD_KEYS if key in spec},
              'agent': str(Path(spec['out_dir']) / 'agent.npz')})
            for spec in training for label, rooms in columns for room in rooms
            for n_learn, learned in stages]


def summarise(training, trained, tests, tested, learn_on=None):
    """One row per (method, train set, column): the seeds' SR in that column (each
    seed's mean over the column's rooms), their mean, 95% CI and spread; the training
    sessions' learning SR (mean over their rooms) beside it. A learn_on column's row also
    counts the seeds that ended lower than they tested before learning on
    (seeds_lower_after_learning)."""
    origin = {}                        # agent file: (method, train set), learning SRs
    for spec, result in zip(training, trained):
        rooms = result.get('rooms', [result])
        origin[str(Path(spec['out_dir']) / 'agent.npz')] = (
            (spec['method'], tuple(spec['scenario'])),
            float(np.mean([room['sr_learning'] for room in rooms])))
    learned, cells = {}, {}
    for key, sr_learning in origin.values():
        learned.setdefault(key, []).append(sr_learning)
    for (label, spec), result in zip(tests, tested):
        (method, train), _ = origin[spec['agent']]
        cells.setdefault((method, train, label), {}).setdefault(spec['seed'], {})[
            spec['scenario']] = result['sr_testing']
    rows = []
    for (method, train, label), by_seed in cells.items():
        per_seed = [float(np.mean(list(rooms.values()))) for rooms in by_seed.values()]
        mean, ci95 = stats.rate_mean_ci95(per_seed)
        rooms = list(dict.fromkeys(room for seed in by_seed.values() for room in seed))
        row = {'method': method, 'trained_on': list(train), 'tested_on': label,
               'rooms': rooms, 'seeds': len(per_seed), 'sr_testing': mean,
               'sr_testing_ci95': list(ci95), 'sr_testing_seeds': stats.spread(per_seed),
               'sr_learning_training': float(np.mean(learned[(method, train)]))}
        row['per_seed'] = per_seed
        if len(rooms) > 1:
            row['sr_testing_rooms'] = {str(room): float(np.mean([seed[room] for seed in
                                                                 by_seed.values()
                                                                 if room in seed]))
                                       for room in rooms}
        rows.append(row)
    if learn_on is not None:       # each zero-shot row beside its learn-on row
        by_column = {(row['method'], tuple(row['trained_on']), row['tested_on']): row
                     for row in rows}
        for (method, train, label), zero_shot in list(by_column.items()):
            learned = by_column.get((method, train, learn_on_label(label, learn_on)))
            if learned is not None:        # both rows list their seeds in training order
                learned['seeds_lower_after_learning'] = sum(
                    after < first for after, first in zip(learned['per_seed'],
                                                          zero_shot['per_seed']))
    return rows


def _percent(value):
    return f'{100 * value:.0f}%'


def table_markdown(summary, command, wall_s):
    """Per method, a table of train sets (rows) by test columns; then, per column of
    several rooms, each room's mean over seeds."""
    lines = ['## Transfer: trained with learning on, tested with learning off', '',
             f'Command: `{command}`  ', f'Wall time: {wall_s:.0f} s', '',
             'Testing SR of agents trained in the rooms of a row (in turn, the paper\'s '
             'learning count in each), tested with learning off: the mean over seeds '
             '[95% t-interval], then the worst seed. A column of several rooms takes each '
             'seed\'s mean over them. SR-learn is the training sessions\' learning SR. A '
             'column "+N learning" is the same agents after N trials of learning in its '
             'rooms, then tested there; "k seeds lower": k seeds ended below their test '
             'before learning on.', '']
    for method in dict.fromkeys(row['method'] for row in summary):
        rows = [row for row in summary if row['method'] == method]
        columns = list(dict.fromkeys(row['tested_on'] for row in rows))
        trains = list(dict.fromkeys(tuple(row['trained_on']) for row in rows))
        cell = {(tuple(row['trained_on']), row['tested_on']): row for row in rows}
        lines += [f'### {method}, {rows[0]["seeds"]} seeds', '',
                  '| trained on | SR-learn | ' + ' | '.join(columns) + ' |',
                  '|---|---|' + '---|' * len(columns)]
        for train in trains:
            first = cell[(train, columns[0])]
            lines.append(
                f'| {_train_label(train)} '
                f'| {_percent(first["sr_learning_training"])} | '
                + ' | '.join(_transfer_cell(cell[(train, column)]) for column in columns) + ' |')
        lines.append('')
        for column in columns:
            grouped = [cell[(train, column)] for train in trains]
            if 'sr_testing_rooms' in grouped[0]:
                names = [Path(room).stem for room in grouped[0]['sr_testing_rooms']]
                lines += [f'{method} in each room of {column} (mean over seeds):', '',
                          '| trained on | ' + ' | '.join(names) + ' |',
                          '|---|' + '---|' * len(names)]
                lines += ['| ' + _train_label(row['trained_on']) + ' | '
                          + ' | '.join(_percent(value) for value in
                                       row['sr_testing_rooms'].values()) + ' |'
                          for row in grouped]
                lines.append('')
    return '\n'.join(lines)


def _train_label(rooms):
    """'1+2+3': a train set's rooms as the table names them (a YAML file by its stem)."""
    return '+'.join(Path(str(room)).stem for room in rooms)


def _transfer_cell(row):
    low, high = row['sr_testing_ci95']
    lower = ('' if 'seeds_lower_after_learning' not in row
             else f', {row["seeds_lower_after_learning"]} seeds lower')
    return (f'{_percent(row["sr_testing"])} [{100 * low:.0f}, {100 * high:.0f}], '
            f'worst {_percent(row["sr_testing_seeds"]["min"])}{lower}')


def transfer(methods, train_sets, test_rooms, seeds, out_dir, workers=2, scheduler=None,
             quick=False, command='snn-nav reproduce --transfer', fresh=False, sensor=None,
             learn_on=None, room_per_seed=False):
    """Train, test, write results.json and table.md to out_dir; return the summary.
    With room_per_seed, a group column's i-th room tests the i-th seed's agent only
    (reproduce.room_owners).

    Both stages keep each session in out_dir/sessions as it finishes and reuse those
    kept by an earlier call, unless `fresh` (a test session is keyed by its agent's
    content, which the same training session always writes bit for bit)."""
    out_dir = Path(out_dir)
    train_sets = [train_rooms(spec) for spec in train_sets]     # bad rooms fail first
    columns = test_columns(test_rooms)
    out_dir.mkdir(parents=True, exist_ok=True)
    n_learn, n_test = (QUICK['n_learn'], QUICK['n_test']) if quick else (None, None)
    seeds = list(seeds)[:QUICK['seeds']] if quick else list(seeds)
    start = time.perf_counter()
    store = SessionStore(out_dir / 'sessions')
    training = training_specs(methods, train_sets, seeds, out_dir / 'agents', n_learn, sensor)
    trained = sweep.run_many(training, workers=workers, scheduler=scheduler, progress=True,
                             store=store, fresh=fresh)
    tests = testing_specs(training, columns, n_test, learn_on)
    if room_per_seed:
        tests = reproduce.owned(tests, reproduce.room_owners(
            group_columns(test_rooms, columns), seeds))
    tested = sweep.run_many([spec for _, spec in tests], workers=workers,
                            scheduler=scheduler, progress=True, store=store, fresh=fresh)
    wall_s = time.perf_counter() - start
    summary = summarise(training, trained, tests, tested, learn_on)
    document = {
        'command': command, 'wall_s': wall_s, 'workers': workers, 'seeds': seeds,
        'train_sets': train_sets, 'test_columns': [[label, rooms] for label, rooms in columns],
        'summary': summary,
        'training': [_without_trials(result) for result in trained],
        'runs': [dict(_without_trials(result), tested_on=label)
                 for (label, _), result in zip(tests, tested)]}
    (out_dir / 'results.json').write_text(json.dumps(document, indent=1))
    (out_dir / 'table.md').write_text(table_markdown(summary, command, wall_s))
    return summary


def _without_trials(result):
    """A result.json without its trial records (one room, or each of several)."""
    if 'rooms' in result:
        return {**result, 'rooms': [_without_trials(room) for room in result['rooms']]}
    return {key: value for key, value in result.items() if key != 'trials'}


def cli_transfer(args):
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    command = reproduce.command_line(
        args, ['--transfer', '--methods ' + ' '.join(args.methods),
               '--train-rooms ' + ' '.join(args.train_rooms),
               '--test-rooms ' + ' '.join(args.test_rooms)]
        + ([] if args.learn_on is None else [f'--learn-on {args.learn_on}']))

    def make_table():
        if args.ablation:
            raise ValueError('--transfer and --ablation: choose one')
        transfer(args.methods, args.train_rooms, args.test_rooms, seeds, args.out,
                 workers=args.workers, scheduler=args.scheduler, quick=args.quick,
                 command=command, fresh=args.fresh,
                 sensor=reproduce.world_keys(args), learn_on=args.learn_on,
                 room_per_seed=args.room_per_seed)
    return reproduce.run_table(args, make_table)

"""Sessions that start from a saved agent or take several rooms, and the transfer table
built from them (`snn-nav run --agent`, `--scenario A B`, `snn-nav reproduce --transfer`)."""
import json

import numpy as np
import pytest

from scenario_files import scenario_data, write_scenario
from snn_nav.cli import main
from snn_nav.experiments import reproduce, transfer
from snn_nav.experiments.session import Session, room_plan, run_session
from sim_node.scenario import load_scenario

RESULT_KEYS = {'method', 'scenario', 'seed', 'sr_learning', 'sr_testing', 'nmv_learning',
               'nmv_testing', 'trials'}


def two_rooms(folder):
    """Two small rooms with their own trial counts: A learns 3 and tests 1, B 1 and 2."""
    room_a = write_scenario(folder, scenario_data(
        name='room_a', trials={family: {'learning': 3, 'testing': 1}
                               for family in ('snn', 'qlearning')}), 'room_a.yaml')
    room_b = write_scenario(folder, scenario_data(
        name='room_b', target={'center_px': [100, 300], 'size_px': [30, 30]},
        start_circles=[{'center_px': [250, 150], 'radius_px': 20}],
        trials={family: {'learning': 1, 'testing': 2} for family in ('snn', 'qlearning')}),
        'room_b.yaml')
    return str(room_a), str(room_b)


def saved(path, *names):
    with np.load(path) as data:
        return {name: data[name].copy() for name in names}


@pytest.mark.parametrize('method,weights', [('Q', ('q',)), ('S4x', ('m_ih', 'm_ho'))])
def test_a_saved_agent_only_tested_drives_as_the_trained_agent_in_memory(tmp_path, method,
                                                                         weights):
    """An agent.npz loaded and tested (--learn 0) is the trained agent itself, random
    stream and all: its trials are those of the in-memory agent, never saved, moved into
    a session of the same seed; testing leaves its weights; learning on moves them."""
    room, _ = two_rooms(tmp_path)
    run_session(method, room, seed=1010, n_learn=2, n_test=0, progress=False,
                out_dir=tmp_path / 'a')
    agent = tmp_path / 'a' / 'agent.npz'
    tested = run_session(method, room, seed=1010, n_learn=0, n_test=2, progress=False,
                         out_dir=tmp_path / 'b', agent=str(agent))

    trained = Session(method, room, 1010)
    trained.run(2, 0, progress=False)
    fresh = Session(method, room, 1010)
    fresh.learner = trained.learner
    expected = fresh.run(0, 2, progress=False)
    untrained = run_session(method, room, seed=1010, n_learn=0, n_test=2, progress=False)
    assert {key: value for key, value in tested.items() if key != 'agent'} == expected
    assert expected['trials'] != untrained['trials']
    assert tested['agent'] == {'file': str(agent.resolve()), 'provenance': {
        'method': method, 'scenarios': [room], 'seed': 1010}}

    before, after = saved(agent, *weights), saved(tmp_path / 'b' / 'agent.npz', *weights)
    assert all(np.array_equal(before[name], after[name]) for name in weights)
    assert json.loads(str(saved(tmp_path / 'b' / 'agent.npz', 'provenance_json')[
        'provenance_json'])) == {'method': method, 'scenarios': [room], 'seed': 1010,
                                 'started_from': tested['agent']}
    run_session(method, room, seed=1011, n_learn=2, n_test=0, progress=False,
                out_dir=tmp_path / 'c', agent=str(agent))
    learned_on = saved(tmp_path / 'c' / 'agent.npz', *weights)
    assert not all(np.array_equal(before[name], learned_on[name]) for name in weights)


def test_an_agent_that_is_not_the_methods_is_one_line_and_exit_2(tmp_path, capsys):
    for method in ('Q', 'S4x'):
        run_session(method, '1', seed=0, n_learn=0, n_test=0, progress=False,
                    out_dir=tmp_path / method)
    overrides = tmp_path / 'overrides.yaml'
    overrides.write_text('{plasticity: {gamma_multiplicative: 1.0e-5}}\n')
    refused = [(['--method', 'S4', '--agent', str(tmp_path / 'Q' / 'agent.npz')],
                'holds a Q-learning agent; --method S4 needs an SNN agent'),
               (['--method', 'Q', '--agent', str(tmp_path / 'S4x' / 'agent.npz')],
                'holds an SNN agent; --method Q needs a Q-learning agent'),
               (['--method', 'S4', '--agent', str(tmp_path / 'S4x' / 'agent.npz')],
                "its config is not --method S4's: it differs in method, "),
               (['--method', 'S4x', '--config', str(overrides), '--agent',
                 str(tmp_path / 'S4x' / 'agent.npz')],
                "its config is not --method S4x's with --config: it differs in "
                'plasticity.gamma_multiplicative'),
               (['--method', 'S4x', '--agent', str(overrides)], 'is not an agent.npz'),
               (['--method', 'S4x', '--agent', str(tmp_path / 'none.npz')], 'cannot be read'),
               (['--method', 'S4x', '--agent', str(tmp_path / 'S4x' / 'agent.npz'),
                 '--out', str(tmp_path / 'S4x')], 'is the agent.npz this session writes')]
    for arguments, message in refused:
        assert main(['run', '--scenario', '1', '--learn', '0', '--test', '0',
                     '--out', str(tmp_path / 'run'), *arguments]) == 2
        error = capsys.readouterr().err
        assert error.startswith('snn-nav run: --agent ') and message in error
        assert error.count('\n') == 1


def test_an_agent_saved_without_provenance_is_of_unknown_origin(tmp_path):
    session = Session('S4x', '1', 0)
    session.learner.agent.save(tmp_path / 'old.npz')
    result = run_session('S4x', '2', seed=0, n_learn=0, n_test=1, progress=False,
                         agent=str(tmp_path / 'old.npz'))
    assert result['agent'] == {'file': str((tmp_path / 'old.npz').resolve()),
                               'provenance': 'unknown'}


def test_rooms_take_turns_in_learning_then_each_is_tested(tmp_path):
    room_a, room_b = two_rooms(tmp_path)
    scenarios = [load_scenario(room_a), load_scenario(room_b)]
    assert [(room, phase) for room, phase, _, _ in room_plan(scenarios, 'S4x')] == [
        (0, 'learning'), (1, 'learning'), (0, 'learning'), (0, 'learning'),
        (0, 'testing'), (1, 'testing'), (1, 'testing')]
    assert [(room, phase) for room, phase, _, _ in room_plan(scenarios, 'S4x', 1, 1)] == [
        (0, 'learning'), (1, 'learning'), (0, 'testing'), (1, 'testing')]

    result = run_session('S4x', [room_a, room_b], seed=7, progress=False)
    assert set(result) == {'method', 'scenarios', 'seed', 'rooms'}
    assert result['scenarios'] == [room_a, room_b] and result['seed'] == 7
    for room, (source, n_learn, n_test) in zip(result['rooms'],
                                               [(room_a, 3, 1), (room_b, 1, 2)]):
        assert set(room) == RESULT_KEYS and room['scenario'] == source
        assert [t['phase'] for t in room['trials']] == ['learning'] * n_learn + \
            ['testing'] * n_test
        arrivals = sum(t['outcome'] == 'arrival' for t in room['trials'][n_learn:])
        assert room['sr_testing'] == pytest.approx(arrivals / n_test)


def test_the_first_room_draws_what_a_one_room_session_draws(tmp_path):
    """Room 0 has the session's world stream (a one-room session is unchanged); each
    further room its own, so the same room twice starts elsewhere."""
    room_a, _ = two_rooms(tmp_path)
    alone = run_session('S4x', room_a, seed=3, n_learn=0, n_test=1, progress=False)
    twice = run_session('S4x', [room_a, room_a], seed=3, n_learn=0, n_test=1,
                        progress=False)
    assert twice['rooms'][0] == alone
    assert twice['rooms'][1]['trials'][0]['path'][0] != alone['trials'][0]['path'][0]


def test_cli_run_in_two_rooms_writes_each_rooms_result_and_figures(tmp_path, capsys):
    room_a, room_b = two_rooms(tmp_path)
    out = tmp_path / 'run'
    assert main(['run', '--method', 'Q', '--scenario', room_a, room_b, '--seed', '2',
                 '--learn', '2', '--test', '1', '--out', str(out)]) == 0
    result = json.loads((out / 'result.json').read_text())
    assert result == run_session('Q', [room_a, room_b], seed=2, n_learn=2, n_test=1,
                                 progress=False)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f'Q scenario {room_a} seed 2: SR learning ')
    assert lines[1].startswith(f'Q scenario {room_b} seed 2: SR learning ')
    for room in ('room1', 'room2'):
        for figure in ('trajectory_learning', 'trajectory_testing', 'learning_curve'):
            assert (out / f'{room}_{figure}.png').stat().st_size > 0


def test_the_launcher_refuses_several_rooms_and_a_wrong_agent(tmp_path, capsys):
    from snn_nav.ros.launch import main as launch
    run_session('Q', '1', seed=0, n_learn=0, n_test=0, progress=False, out_dir=tmp_path / 'q')
    for arguments, message in [
            (['--method', 'Q', '--scenario', '1', '2'],
             '--scenario 1 2: a session over ROS takes one scenario'),
            (['--method', 'S4', '--scenario', '1', '--agent', str(tmp_path / 'q' / 'agent.npz')],
             'holds a Q-learning agent; --method S4 needs an SNN agent')]:
        assert launch([*arguments, '--out', str(tmp_path / 'ros')]) == 2
        error = capsys.readouterr().err
        assert error.startswith('run_experiment: ') and message in error
    assert not (tmp_path / 'ros').exists()          # refused before anything is written


def test_transfer_summary_takes_each_seeds_mean_over_a_columns_rooms():
    training = [{'method': 'S4x', 'scenario': ['1'], 'seed': seed, 'out_dir': f'a{seed}'}
                for seed in (0, 1)]
    trained = [{'sr_learning': 0.5}, {'sr_learning': 0.7}]
    srs = {(0, 'x'): 1.0, (0, 'y'): 0.5, (1, 'x'): 0.0, (1, 'y'): 0.5, (0, '4'): 0.25,
           (1, '4'): 0.75}
    tests = [(label, {'method': 'S4x', 'seed': seed, 'scenario': room,
                      'agent': f'a{seed}/agent.npz'})
             for seed in (0, 1) for label, rooms in (('g', ('x', 'y')), ('scenario 4', ('4',)))
             for room in rooms]
    tested = [{'sr_testing': srs[(spec['seed'], spec['scenario'])]} for _, spec in tests]
    group, single = transfer.summarise(training, trained, tests, tested)
    assert group['tested_on'] == 'g' and group['rooms'] == ['x', 'y']
    assert group['sr_testing'] == pytest.approx(0.5)             # seeds 0.75 and 0.25
    assert group['sr_testing_seeds'] == {'min': 0.25, 'median': 0.5, 'max': 0.75}
    assert group['sr_testing_rooms'] == {'x': 0.5, 'y': 0.5}
    assert group['sr_learning_training'] == pytest.approx(0.6)
    assert single['sr_testing'] == pytest.approx(0.5) and 'sr_testing_rooms' not in single
    assert single['sr_testing_seeds']['min'] == 0.25


def test_quick_transfer_writes_a_row_per_train_set_and_a_column_per_test_room(tmp_path):
    room_a, room_b = two_rooms(tmp_path)
    out = tmp_path / 'transfer'
    assert main(['reproduce', '--transfer', '--quick', '--seeds', '2', '--first-seed', '1000',
                 '--methods', 'S4x', '--workers', '1', '--train-rooms', f'{room_a},{room_b}',
                 room_b, '--test-rooms', room_a, 'generated:0-1', '--out', str(out)]) == 0
    document = json.loads((out / 'results.json').read_text())
    assert [(row['trained_on'], row['tested_on'], row['rooms'], row['seeds'])
            for row in document['summary']] == [
        ([room_a, room_b], 'room_a', [room_a], 2),
        ([room_a, room_b], 'generated 0-1', ['generated0', 'generated1'], 2),
        ([room_b], 'room_a', [room_a], 2),
        ([room_b], 'generated 0-1', ['generated0', 'generated1'], 2)]
    assert len(document['training']) == 2 * 2 and len(document['runs']) == 2 * 2 * 3
    for run in document['runs']:            # learning off, one testing trial (--quick)
        assert run['sr_learning'] is None and run['sr_testing'] in (0.0, 1.0)
    for row in document['summary']:        # a seed's SR in a column: its rooms' mean
        runs = [run for run in document['runs'] if run['tested_on'] == row['tested_on']
                and run['agent']['provenance']['scenarios'] == row['trained_on']]
        per_seed = [np.mean([run['sr_testing'] for run in runs if run['seed'] == seed])
                    for seed in (1000, 1001)]
        assert row['sr_testing'] == pytest.approx(np.mean(per_seed))
        assert row['sr_testing_seeds']['min'] == pytest.approx(min(per_seed))
    both = json.loads((out / 'agents' / 'S4x_room_a+room_b_seed1000' / 'result.json')
                      .read_text())
    assert [[t['phase'] for t in room['trials']] for room in both['rooms']] == \
        [['learning'] * 2] * 2
    table = (out / 'table.md').read_text()
    assert '| trained on | SR-learn | room_a | generated 0-1 |' in table
    assert '| room_a+room_b | ' in table and '| room_b | ' in table
    assert '| trained on | generated0 | generated1 |' in table


def test_learning_on_is_a_column_beside_its_test_that_counts_the_seeds_it_lowered():
    training = [{'method': 'S4x', 'scenario': ['1'], 'seed': seed, 'out_dir': f'a{seed}'}
                for seed in (0, 1, 2)]
    tests = transfer.testing_specs(training, [('scenario 4', ['4'])], n_test=5, learn_on=20)
    assert [(label, spec['seed'], spec['n_learn'], spec['n_test']) for label, spec in tests] == [
        (label, seed, n_learn, 5) for seed in (0, 1, 2)
        for label, n_learn in (('scenario 4', 0), ('scenario 4, +20 learning', 20))]
    before, after = {0: 0.5, 1: 0.75, 2: 1.0}, {0: 0.75, 1: 0.5, 2: 0.25}
    tested = [{'sr_testing': (after if spec['n_learn'] else before)[spec['seed']]}
              for _, spec in tests]
    zero_shot, learned_on = transfer.summarise(training, [{'sr_learning': 0.5}] * 3, tests,
                                               tested, learn_on=20)
    assert zero_shot['tested_on'] == 'scenario 4' and 'seeds_lower_after_learning' not in zero_shot
    assert learned_on['tested_on'] == 'scenario 4, +20 learning'
    assert learned_on['seeds_lower_after_learning'] == 2          # seeds 1 and 2
    assert '2 seeds lower' in transfer.table_markdown([zero_shot, learned_on], 'cmd', 1.0)


def test_room_per_seed_tests_each_agent_in_its_own_room_of_a_group_column():
    training = [{'method': 'S4x', 'scenario': ['1'], 'seed': seed, 'out_dir': f'a{seed}'}
                for seed in (0, 1)]
    specs = ['doorway:0-1', '4']
    columns = transfer.test_columns(specs)
    assert columns == [('doorway 0-1', ['doorway0', 'doorway1']), ('scenario 4', ['4'])]
    tests = reproduce.owned(transfer.testing_specs(training, columns), reproduce.room_owners(
        transfer.group_columns(specs, columns), [0, 1]))
    assert [(label, spec['scenario'], spec['seed']) for label, spec in tests] == [
        ('doorway 0-1', 'doorway0', 0), ('scenario 4', '4', 0),
        ('doorway 0-1', 'doorway1', 1), ('scenario 4', '4', 1)]
    tested = [{'sr_testing': value} for value in (0.25, 1.0, 0.75, 0.5)]
    door, four = transfer.summarise(training, [{'sr_learning': 0.5}] * 2, tests, tested)
    assert door['per_seed'] == [0.25, 0.75] and four['per_seed'] == [1.0, 0.5]
    assert door['sr_testing_rooms'] == {'doorway0': 0.25, 'doorway1': 0.75}

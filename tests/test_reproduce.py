"""`snn-nav reproduce`: the grid end to end, its statistics, and parallel = serial."""
import json
import math

import pytest

from snn_nav.cli import main
from snn_nav.experiments import reproduce, stats


def test_t_quantile_matches_closed_forms():
    # dof 1 is the Cauchy distribution; dof 2 has t = (2p - 1) sqrt(2 / (4 p (1 - p))).
    assert stats.t_quantile(0.975, 1) == pytest.approx(math.tan(math.pi * 0.475), rel=1e-9)
    p = 0.975
    assert stats.t_quantile(p, 2) == pytest.approx((2 * p - 1) * math.sqrt(2 / (4 * p * (1 - p))),
                                                   rel=1e-9)
    assert stats.t_quantile(0.025, 9) == pytest.approx(-stats.t_quantile(0.975, 9), rel=1e-9)
    # Large dof tends to the normal quantile 1.959964.
    assert stats.t_quantile(0.975, 100000) == pytest.approx(1.959964, abs=1e-4)


def test_mean_ci95_by_hand():
    # Values 0, 1 (dof 1): mean 0.5, s = sqrt(0.5), half width = t * s / sqrt(2) = t / 2.
    mean, (low, high) = stats.mean_ci95([0.0, 1.0])
    half = math.tan(math.pi * 0.475) / 2
    assert mean == 0.5
    assert (low, high) == pytest.approx((0.5 - half, 0.5 + half))
    mean, interval = stats.mean_ci95([0.9, 0.9, 0.9])
    assert mean == pytest.approx(0.9) and interval == pytest.approx((0.9, 0.9))
    with pytest.raises(ValueError, match='at least one'):
        stats.mean_ci95([])


def test_summarise_groups_by_method_and_scenario():
    runs = [{'method': 'S4', 'scenario': 1, 'seed': seed, 'sr_learning': sr,
             'sr_testing': 1.0, 'nmv_learning': 3.0, 'nmv_testing': float(seed)}
            for seed, sr in enumerate((0.5, 0.7))]
    (row,) = reproduce.summarise(['S4', 'S4'], runs)
    assert row['method'] == 'S4' and row['scenario'] == 1 and row['seeds'] == 2
    assert row['sr_learning'] == pytest.approx(0.6)
    # Two seeds give a wide interval: t = 12.7, half width 12.7 * 0.141 / 1.41 = 1.27;
    # a success rate's interval is clipped to [0, 1], a count's (N_mv) is not.
    assert row['sr_learning_ci95'] == [0.0, 1.0]
    half = math.tan(math.pi * 0.475) * math.sqrt(0.5) / math.sqrt(2)
    assert row['nmv_testing_ci95'] == pytest.approx([0.5 - half, 0.5 + half])
    assert row['sr_testing_ci95'] == [1.0, 1.0]


def _quick(tmp_path, workers):
    out = tmp_path / f'workers{workers}'
    assert main(['reproduce', '--quick', '--seeds', '2', '--first-seed', '1000',
                 '--methods', 'Q', 'S4', '--scenarios', '2', '--workers', str(workers),
                 '--out', str(out)]) == 0
    return json.loads((out / 'results.json').read_text()), (out / 'table.md').read_text()


def test_quick_reproduce_end_to_end_and_parallel_equals_serial(tmp_path):
    serial, table = _quick(tmp_path, 1)
    parallel, _ = _quick(tmp_path, 2)
    assert len(serial['runs']) == 2 * 2
    assert [(r['method'], r['scenario']) for r in serial['summary']] == [('Q', 2), ('S4', 2)]
    for row in serial['summary']:
        assert row['seeds'] == 2
        for key in ('sr_learning', 'sr_testing', 'nmv_testing'):
            low, high = row[f'{key}_ci95']
            assert low <= row[key] <= high
        assert 0.0 <= row['sr_testing'] <= 1.0
    # The paper's numbers sit beside ours: Q-learning's 4.05% and 0%, S4's 40% and 90%.
    assert '| S4: M-RM, E+I hidden | 2 |' in table and '| 90% |' in table and '4.05%' in table
    assert parallel['runs'] == serial['runs']
    assert parallel['summary'] == serial['summary']


def test_bad_scenario_is_named_before_any_run(tmp_path, capsys):
    assert main(['reproduce', '--quick', '--scenarios', '1', 'nowhere.yaml',
                 '--out', str(tmp_path / 'out')]) == 2
    assert 'nowhere.yaml' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


def test_the_papers_orderings_are_checked_on_each_kind_of_row():
    def row(method, sr):
        return {'method': method, 'scenario': 1, 'sr_testing': sr}
    summary = [row('Q', 0.5), row('S1', 0.6), row('S2', 0.7), row('S3', 0.5), row('S4', 0.65),
               row('S3x', 0.9), row('S4x', 0.9)]
    checks = {(kind, claim): (holds, failed)
              for kind, claim, _, holds, failed in reproduce.ordering_checks(summary)}
    assert checks['faithful', 'every SNN beats Q-learning'] == (False, 'S3 50% vs Q 50%')
    assert checks['faithful', 'M-RM >= A-RM (S2 >= S1, S4 >= S3)'] == (True, '')
    assert checks['faithful', 'S4 >= every other SNN'] == (False, 'S4 65% vs S2 70%')
    assert checks['extended', 'M-RM >= A-RM (S4x >= S3x)'] == (True, '')   # a tie holds
    assert checks['extended', 'S4x beats S4 (the extension helps)'] == (True, '')
    only_paper = reproduce.ordering_checks(summary[:5])     # no extended rows: not checked
    assert {kind for kind, *_ in only_paper} == {'faithful'}


def test_the_goal_seeking_ablation_moves_one_departure_at_a_time():
    from snn_nav.experiments.methods import method_config
    from snn_nav.snn.config import to_dict

    def flat(cfg):
        return {f'{section}.{name}': value for section, values in to_dict(cfg).items()
                if isinstance(values, dict) for name, value in values.items()}
    variants = reproduce.ABLATIONS['goal_seeking']
    assert [label for label, _, _ in variants][::len(variants) - 1] == ['S4', 'S4x']
    for label, method, overrides in variants[1:-1]:
        changed = {path for path, value in flat(method_config(method, overrides)).items()
                   if value != flat(method_config(method))[path]}
        assert changed == set(overrides), label
    added = {next(iter(o)) for label, _, o in variants if label.startswith('S4 + ')}
    removed = {next(iter(o)) for label, _, o in variants if label.startswith('S4x - ')}
    assert added == removed and len(added) == 9


def test_the_structured_rooms_ablation_steps_each_departure_back_and_all_three():
    from snn_nav.experiments.methods import method_config
    variants = reproduce.ABLATIONS['structured_rooms']
    assert variants[0] == ('S4r', 'S4r', None)
    s4r = method_config('S4r')
    steps = [method_config(method, overrides) for _, method, overrides in variants[1:]]
    assert [cfg.network.ultrasonic_code for cfg in steps] == ['proximity', 'graded', 'graded',
                                                              'graded', 'proximity']
    assert [cfg.network.target_near_obstacle for cfg in steps] == [
        'fade_beyond_target', 'fade', 'silent', 'fade_beyond_target', 'silent']
    assert [cfg.plasticity.normalization for cfg in steps] == ['incoming_sum'] * 3 + ['none'] * 2
    assert s4r.reward.side_rule == 'nearest_reading' == steps[1].reward.side_rule
    assert steps[0].reward.side_rule == steps[-1].reward.side_rule == 'nearest_interval'


def test_room_per_seed_gives_each_seed_its_own_room_of_a_group(tmp_path, capsys):
    out = tmp_path / 'paired'
    assert main(['reproduce', '--quick', '--seeds', '2', '--first-seed', '1000',
                 '--methods', 'S4', '--scenarios', 'doorway:3-4', '2', '--room-per-seed',
                 '--out', str(out)]) == 0
    document = json.loads((out / 'results.json').read_text())
    # the group's rooms one seed each, in order; a room of no group every seed
    assert sorted((str(run['scenario']), run['seed']) for run in document['runs']) == [
        ('2', 1000), ('2', 1001), ('doorway3', 1000), ('doorway4', 1001)]
    (group,) = document['groups']
    assert group['seeds'] == 2 and group['rooms'] == ['doorway3', 'doorway4']
    assert '--room-per-seed' in (out / 'table.md').read_text()
    # a group that does not match the seeds is one line, before any run
    capsys.readouterr()
    assert main(['reproduce', '--quick', '--seeds', '2', '--methods', 'S4', '--scenarios',
                 'doorway:0-2', '--room-per-seed', '--out', str(tmp_path / 'bad')]) == 2
    assert capsys.readouterr().err == ('snn-nav reproduce: --room-per-seed: doorway 0-2 has '
                                       '3 rooms for 2 seeds\n')
    assert not (tmp_path / 'bad').exists()

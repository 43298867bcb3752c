"""`snn-nav tune`: a study on SQLite that a second call resumes; the objective's tie-break."""
import pytest

from snn_nav.cli import main
from snn_nav.experiments import tune
from snn_nav.experiments.methods import METHODS, method_config
from snn_nav.snn import config

optuna = pytest.importorskip('optuna')

TINY = ['tune', '--method', 'S4', '--scenario', '1', '--seeds', '1', '--learn', '1',
        '--test', '1']


def _study(out_dir):
    return optuna.load_study(study_name='tune-S4-scenario1',
                             storage=f'sqlite:///{out_dir / "optuna.db"}')


def test_tune_writes_a_study_that_a_second_call_resumes(tmp_path):
    assert main(TINY + ['--trials', '3', '--out', str(tmp_path)]) == 0
    first = tune.complete_trials(_study(tmp_path))
    assert len(first) == 3
    assert main(TINY + ['--trials', '4', '--out', str(tmp_path)]) == 0
    study = _study(tmp_path)
    trials = tune.complete_trials(study)
    assert len(trials) == 4
    assert [t.params for t in trials[:3]] == [t.params for t in first]   # resumed, not redone
    overrides = config.load_overrides(tmp_path / 'best.yaml')
    cfg = method_config('S4', overrides)
    best = study.best_params
    assert cfg.plasticity.gamma_multiplicative == best['plasticity.gamma_multiplicative']
    assert cfg.steering.gain_deg_per_hz == best['steering.gain_deg_per_hz']
    assert cfg.reward.k == 1.3 and cfg.plasticity.a_plus_mv == 1.0     # fixed by the paper
    for plot in ('history.png', 'importance.png'):
        assert (tmp_path / plot).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_a_study_refuses_trials_made_another_way(tmp_path, capsys):
    assert main(TINY + ['--trials', '1', '--out', str(tmp_path)]) == 0
    assert main(TINY + ['--trials', '2', '--seeds', '2', '--out', str(tmp_path)]) == 2
    assert "pick another --study name" in capsys.readouterr().err
    assert len(tune.complete_trials(_study(tmp_path))) == 1


@pytest.mark.parametrize('url, problem', [
    ('nosuchdb://host/db', 'cannot open the database'),
    ('sqlite:////nonexistent-dir/optuna.db', 'unable to open database file'),
    ('not a url', 'not an SQLAlchemy URL'),
    ('postgresql://user:secret@127.0.0.1:9/db', 'driver is not installed|cannot open'),
])
def test_bad_storage_url_is_a_clear_error(tmp_path, capsys, url, problem):
    assert main(TINY + ['--trials', '1', '--storage', url, '--out', str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith('snn-nav tune: --storage ')
    assert 'secret' not in error and 'Traceback' not in error
    assert any(part in error for part in problem.split('|'))


def test_tuning_on_reported_seeds_is_refused(tmp_path, capsys):
    assert main(TINY + ['--first-seed', '9', '--out', str(tmp_path)]) == 2
    assert 'tuning seeds [9] are reported seeds' in capsys.readouterr().err


def test_search_space_is_the_open_parameters_of_the_rule_in_use():
    paths = {method: [p.path for p in tune.search_space(method)] for method in METHODS}
    for method, rule in (('S1', 'additive'), ('S2', 'multiplicative'),
                         ('S3', 'additive'), ('S4', 'multiplicative')):
        gammas = [path for path in paths[method] if 'gamma' in path]
        assert gammas == [f'plasticity.gamma_{rule}']
    assert paths['Q'] == ['alpha', 'discount']
    for method in ('S4', 'Q'):
        # Every searched path is a real config field: setting it to its upper bound shows.
        space = tune.search_space(method)
        highs = tune.nested({parameter.path: parameter.high for parameter in space})
        cfg = config.to_dict(method_config(method, highs))
        for parameter in space:
            node = cfg
            for part in parameter.path.split('.'):
                node = node[part]
            assert node == parameter.high


def test_objective_breaks_sr_ties_by_steering_moves_only():
    def results(sr, nmv):
        return [{'sr_testing': sr, 'nmv_testing': nmv}]
    assert tune.objective_value(results(0.5, 3.0))[0] > tune.objective_value(results(0.5, 40.0))[0]
    # One more success among 2,499 testing trials outweighs the most steering (all 400 steps).
    one_more_success = tune.objective_value(results(0.5 + 1 / 2499, 400.0))[0]
    assert one_more_success > tune.objective_value(results(0.5, 0.0))[0]
    value, sr, nmv = tune.objective_value([{'sr_testing': 1.0, 'nmv_testing': 10.0},
                                           {'sr_testing': 0.5, 'nmv_testing': 20.0}])
    assert (sr, nmv) == (0.75, 15.0) and value == pytest.approx(0.75 - 15e-6)

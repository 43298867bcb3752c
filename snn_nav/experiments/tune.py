"""`snn-nav tune`: an Optuna search over the parameters the paper leaves open.

Only model.md's Choices are searched (gamma of the method's rule, LIF constants, the
eligibility time constant, the SNN window, the steering gain; alpha and the discount for
Q-learning); what the paper fixes (k, A+/A-, tau+/-, weight bounds, epsilon) never moves.
Each trial runs one session per tuning seed (from 1000 up, disjoint from the reported
seeds 0-9) through `sweep`, so the seeds of a trial share a local pool or a Dask
cluster. The study lives in an SQLAlchemy database (a SQLite file in --out by default),
so an interrupted search resumes and several `tune` processes on several hosts share one
study; each stops when the study holds --trials complete trials.

Objective (maximised): mean testing SR - NMV_TIE_BREAK * mean testing N_mv. N_mv is at
most the step limit (400) per trial, so the penalty is at most 1/2500: it never
outweighs one more testing success among fewer than 2,500 testing trials, and only
breaks ties between equal success rates in favour of straighter paths.
"""
import statistics
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import yaml

from sim_node.scenario import ScenarioError, load_scenario
from snn_nav.experiments import sweep
from snn_nav.experiments.methods import method_config
from snn_nav.snn.config import snn_config

NMV_TIE_BREAK = 1e-6
REPORTED_SEEDS = range(0, 10)      # `snn-nav reproduce`'s default seeds: never tuned on
HEARTBEAT_S = 10                   # a running trial's sign of life in the storage
GRACE_S = 60                       # a trial silent this long died: failed and retried
CONNECT_TIMEOUT_S = 5              # for network databases (PostgreSQL, MySQL)


class TuneError(RuntimeError):
    """A search that cannot start or go on; the message names the input at fault."""


@dataclass(frozen=True)
class OpenParameter:
    """One searched Choice (model.md): its dotted config path and its range."""
    path: str
    low: float
    high: float
    log: bool = False
    step: float | None = None

    def suggest(self, trial):
        return trial.suggest_float(self.path, self.low, self.high, log=self.log,
                                   step=self.step)


# Around model.md section 4's feasibility value 2e-5 (5x larger collapsed); A's scaled by 2.5 mV.
GAMMA = {'multiplicative': OpenParameter('plasticity.gamma_multiplicative', 2e-6, 1e-4, log=True),
         'additive': OpenParameter('plasticity.gamma_additive', 5e-6, 2.5e-4, log=True)}
SNN_SPACE = (
    OpenParameter('neuron.tau_m_ms', 10.0, 40.0),
    OpenParameter('neuron.v_th_mv', -60.0, -45.0),        # 5-20 mV above v_rest (-65)
    OpenParameter('plasticity.tau_z_ms', 10.0, 50.0),
    OpenParameter('simulation.window_ms', 200.0, 1000.0, step=100.0),
    OpenParameter('steering.gain_deg_per_hz', 0.25, 4.0, log=True),
)
Q_SPACE = (
    OpenParameter('alpha', 0.01, 0.5, log=True),
    OpenParameter('discount', 0.5, 0.99),
)


def search_space(method):
    """The open parameters of `method`: only the gamma of the rule it uses."""
    if method == 'Q':
        return Q_SPACE
    return (GAMMA[snn_config(method).plasticity.rule],) + SNN_SPACE


def nested(dotted):
    """{'a.b': v} -> {'a': {'b': v}}: the layout of the presets and of --config files."""
    tree = {}
    for path, value in dotted.items():
        *sections, name = path.split('.')
        node = tree
        for section in sections:
            node = node.setdefault(section, {})
        node[name] = value
    return tree


def objective_value(results):
    """(objective, mean testing SR, mean testing N_mv) of one trial's sessions."""
    sr = statistics.fmean(result['sr_testing'] for result in results)
    nmv = statistics.fmean(result['nmv_testing'] for result in results)
    return sr - NMV_TIE_BREAK * nmv, sr, nmv


def shown_url(url):
    """`url` with its password hidden, or TuneError if it is no SQLAlchemy URL."""
    import sqlalchemy
    try:
        return sqlalchemy.engine.make_url(url).render_as_string(hide_password=True)
    except sqlalchemy.exc.ArgumentError:
        raise TuneError(f'--storage {url!r}: not an SQLAlchemy URL (e.g. '
                        f'sqlite:///runs/tune/optuna.db or '
                        f'postgresql://user:password@host/db)') from None


def open_storage(url):
    """An Optuna RDB storage at `url`, or TuneError within seconds naming the problem."""
    import optuna
    shown = shown_url(url)
    network = url.startswith(('postgresql', 'mysql'))
    engine_kwargs = {'connect_args': {'connect_timeout': CONNECT_TIMEOUT_S}} if network else {}
    try:
        with warnings.catch_warnings():     # heartbeats are 'experimental' since Optuna 2.8
            warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
            return optuna.storages.RDBStorage(
                url, engine_kwargs=engine_kwargs, heartbeat_interval=HEARTBEAT_S,
                grace_period=GRACE_S, heartbeat_stale_trial_callback=(
                    optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=1)))
    except ImportError as error:
        raise TuneError(f'--storage {shown}: its database driver is not installed ({error}); '
                        f'for PostgreSQL: pip install psycopg2-binary') from None
    except Exception as error:     # SQLAlchemy's errors for a bad dialect, host or file
        first_line = str(error).splitlines()[0]
        raise TuneError(f'--storage {shown}: cannot open the database: {first_line}') from None


def load_study(storage, name, identity):
    """Create or join study `name`; a study made for other runs is refused, not mixed."""
    import optuna
    study = optuna.create_study(storage=storage, study_name=name, direction='maximize',
                                load_if_exists=True)
    stored = {key: study.user_attrs[key] for key in identity if key in study.user_attrs}
    if not stored:
        for key, value in identity.items():
            study.set_user_attr(key, value)
    elif stored != identity:
        raise TuneError(f'study {name!r} was made for {stored}, not {identity}; '
                        f'pick another --study name')
    return study


def make_objective(place, method, scenario, seeds, n_learn, n_test):
    space = search_space(method)

    def objective(trial):
        overrides = nested({parameter.path: parameter.suggest(trial) for parameter in space})
        specs = [{'method': method, 'scenario': scenario, 'seed': seed, 'n_learn': n_learn,
                  'n_test': n_test, 'overrides': overrides} for seed in seeds]
        value, sr, nmv = objective_value(place.map(specs, progress=False))
        trial.set_user_attr('sr_testing', sr)
        trial.set_user_attr('nmv_testing', nmv)
        return value

    return objective


def complete_trials(study):
    import optuna
    return study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))


def best_yaml(study):
    """The best trial's parameters as `snn-nav run --config` overrides, with provenance."""
    best = study.best_trial
    attrs = study.user_attrs
    header = [f'# snn-nav tune: study {study.study_name!r}, best of '
              f'{len(complete_trials(study))} trials (trial {best.number})',
              f'# method {attrs["method"]}, scenario {attrs["scenario"]}, seeds '
              f'{attrs["seeds"]}, {attrs["n_learn"]} learning + {attrs["n_test"]} testing trials',
              f'# mean testing SR {best.user_attrs["sr_testing"]:.3f}, mean testing N_mv '
              f'{best.user_attrs["nmv_testing"]:.2f} (objective {best.value:.6f})']
    return '\n'.join(header) + '\n' + yaml.safe_dump(nested(best.params), sort_keys=False)


def save_plots(study, out_dir):
    """Optuna's optimisation history and parameter importances as PNG files."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import optuna
    from optuna.visualization import matplotlib as optuna_plots
    written = []
    plots = [('history.png', optuna_plots.plot_optimization_history)]
    if len(complete_trials(study)) >= 2:      # importances need a spread of trials
        plots.append(('importance.png', optuna_plots.plot_param_importances))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
        for name, plot in plots:
            axes = plot(study)
            axes.figure.savefig(out_dir / name, dpi=120, bbox_inches='tight')
            plt.close(axes.figure)
            written.append(out_dir / name)
    return written


def tune(method, scenario, trials, seeds, out_dir, storage=None, study_name=None,
         scheduler=None, workers=1, n_learn=None, n_test=None):
    """Run the study up to `trials` complete trials; (study, files written: best.yaml, plots)."""
    import optuna
    seeds = list(seeds)
    if trials < 0:
        raise TuneError(f'--trials must be >= 0, got {trials}')
    if not seeds:
        raise TuneError('--seeds must be >= 1')
    reported = sorted(set(seeds) & set(REPORTED_SEEDS))
    if reported:
        raise TuneError(f'tuning seeds {reported} are reported seeds (0-9); '
                        f'tune on --first-seed 1000 or above')
    if n_test is not None and n_test < 1:
        raise TuneError(f'--test must be >= 1 (the objective is testing SR), got {n_test}')
    try:
        load_scenario(str(scenario))
    except ScenarioError as error:
        raise TuneError(f'--scenario {scenario!r}: {error}') from None
    try:
        method_config(method, nested({p.path: p.low for p in search_space(method)}))
    except ValueError as error:
        raise TuneError(f'search space of {method} does not fit its config: {error}') from None
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    storage_url = storage or f'sqlite:///{(out_dir / "optuna.db").resolve()}'
    study_name = study_name or f'tune-{method}-scenario{scenario}'
    identity = {'method': method, 'scenario': str(scenario), 'seeds': seeds,
                'n_learn': n_learn, 'n_test': n_test}
    study = load_study(open_storage(storage_url), study_name, identity)
    done = len(complete_trials(study))
    remaining = max(trials - done, 0)
    print(f'tune: study {study_name!r} at {shown_url(storage_url)} has {done} complete trials; '
          f'running {remaining} more', file=sys.stderr)
    if remaining:
        enough = optuna.study.MaxTrialsCallback(trials, states=(optuna.trial.TrialState.COMPLETE,))
        with sweep.runner(workers, scheduler) as place:
            objective = make_objective(place, method, scenario, seeds, n_learn, n_test)
            study.optimize(objective, n_trials=remaining, callbacks=[enough])
    if not complete_trials(study):
        raise TuneError(f'study {study_name!r} has no complete trial yet')
    (out_dir / 'best.yaml').write_text(best_yaml(study))
    return study, [out_dir / 'best.yaml'] + save_plots(study, out_dir)


def cli_tune(args):
    try:
        seeds = range(args.first_seed, args.first_seed + args.seeds)
        study, written = tune(args.method, args.scenario, args.trials, seeds, args.out,
                              storage=args.storage, study_name=args.study,
                              scheduler=args.scheduler, workers=args.workers,
                              n_learn=args.learn, n_test=args.test)
    except (TuneError, sweep.SweepError) as error:
        print(f'snn-nav tune: {error}', file=sys.stderr)
        return 2
    best = study.best_trial
    print(f'best of {len(complete_trials(study))} trials: trial {best.number}, mean testing SR '
          f'{best.user_attrs["sr_testing"]:.3f}, N_mv {best.user_attrs["nmv_testing"]:.2f}')
    for path, value in best.params.items():
        print(f'  {path}: {value:.6g}')
    print('written: ' + ', '.join(str(path) for path in written)
          + ' (best.yaml: for snn-nav run --config)')
    return 0

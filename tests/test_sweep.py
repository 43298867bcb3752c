"""Sweeps on a loopback Dask LocalCluster: the local pool's results, and no run lost."""
import json
import os
import signal
import threading
import time

import pytest

from snn_nav.cli import main
from snn_nav.experiments import reproduce, sweep

distributed = pytest.importorskip('distributed')

QUICK_ARGS = ['reproduce', '--quick', '--seeds', '1', '--first-seed', '1000',
              '--methods', 'Q', 'S4', '--scenarios', '1']


@pytest.fixture(scope='module')
def cluster():
    """Two single-threaded worker processes and a scheduler, all on 127.0.0.1."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as local:
        yield local


def _results(out_dir):
    document = json.loads((out_dir / 'results.json').read_text())
    return document['runs'], document['summary']


@pytest.fixture(scope='module')
def pool_results(tmp_path_factory):
    """`reproduce --quick` on the local process pool: what every cluster run must match."""
    out_dir = tmp_path_factory.mktemp('pool')
    assert main(QUICK_ARGS + ['--workers', '2', '--out', str(out_dir)]) == 0
    return _results(out_dir)


def test_reproduce_on_dask_equals_local_pool(cluster, pool_results, tmp_path):
    assert main(QUICK_ARGS + ['--scheduler', cluster.scheduler_address,
                              '--out', str(tmp_path)]) == 0
    pool_runs, pool_summary = pool_results
    dask_runs, dask_summary = _results(tmp_path)
    assert [(run['method'], run['seed']) for run in pool_runs] == [('Q', 1000), ('S4', 1000)]
    assert dask_runs == pool_runs
    assert dask_summary == pool_summary


def _kill_worker_running(client, method, sweeping):
    """SIGKILL the worker process that holds a run of `method`; its key, or None."""
    pids = client.run(os.getpid)
    while sweeping.is_alive():
        for worker, keys in client.processing().items():
            for key in keys:
                if key.startswith(f'snn-nav-{method}-'):
                    os.kill(pids[worker], signal.SIGKILL)
                    return key
        time.sleep(0.01)
    return None


def _times_started(client, key):
    story = client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.story(key))
    return sum(1 for entry in story if entry[0] == key and entry[2] == 'processing')


def test_killed_worker_loses_no_run(cluster, pool_results):
    pool_runs = pool_results[0]
    specs = [{'method': run['method'], 'scenario': 1, 'seed': run['seed'],
              'n_learn': reproduce.QUICK['n_learn'], 'n_test': reproduce.QUICK['n_test'],
              'probe': True} for run in pool_runs]
    outcome = {}

    def sweep_on_cluster():
        outcome['results'] = sweep.run_many(specs, scheduler=cluster.scheduler_address,
                                            progress=False)

    with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        sweeping = threading.Thread(target=sweep_on_cluster)
        sweeping.start()
        killed_key = _kill_worker_running(client, 'S4', sweeping)   # seconds long, unlike Q
        sweeping.join()
        assert killed_key is not None
        assert _times_started(client, killed_key) >= 2     # rescheduled, not lost
    results = outcome['results']
    assert len(results) == len(specs) == 2
    for result, pool_run in zip(results, pool_runs):   # reproduce's runs: + variant, - trials
        expected = {key: value for key, value in pool_run.items() if key != 'variant'}
        assert {key: result[key] for key in expected} == expected


def test_unreachable_scheduler_is_a_clear_error(tmp_path, capsys):
    assert main(QUICK_ARGS + ['--scheduler', 'tcp://127.0.0.1:9', '--out', str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("snn-nav reproduce: cannot reach the Dask scheduler at "
                            "'tcp://127.0.0.1:9' within 3 s")
    assert 'Traceback' not in error


def test_bad_specs_are_named():
    with pytest.raises(ValueError, match=r"spec 1 \(S4 scenario 1 seed 3\): unknown keys"):
        sweep.run_many([{'method': 'S4', 'scenario': 1, 'seed': 2},
                        {'method': 'S4', 'scenario': 1, 'seed': 3, 'sed': 4}])
    with pytest.raises(ValueError, match=r"spec 0: missing keys \['seed'\]"):
        sweep.run_many([{'method': 'S4', 'scenario': 1}])
    with pytest.raises(ValueError, match='workers: expected an integer >= 1, got 0'):
        sweep.run_many([{'method': 'S4', 'scenario': 1, 'seed': 2}], workers=0)

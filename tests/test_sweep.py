"""Sweeps on loopback Dask clusters: the local pool's results, no run lost to a dead
worker, and a lost scheduler that costs no finished run."""
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from snn_nav.cli import main
from snn_nav.experiments import sweep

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
    return document['runs'], document['summary'], _table(out_dir)


@pytest.fixture(scope='module')
def pool_results(tmp_path_factory):
    """`reproduce --quick` on the local process pool: what every cluster run must match."""
    out_dir = tmp_path_factory.mktemp('pool')
    assert main(QUICK_ARGS + ['--workers', '2', '--out', str(out_dir)]) == 0
    return _results(out_dir)


def test_reproduce_on_dask_equals_local_pool(cluster, pool_results, tmp_path):
    assert main(QUICK_ARGS + ['--scheduler', cluster.scheduler_address,
                              '--out', str(tmp_path)]) == 0
    pool_runs, pool_summary, _ = pool_results
    dask_runs, dask_summary, _ = _results(tmp_path)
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


def _table(out_dir):
    """table.md without its timing line, its --out named OUT."""
    table = (out_dir / 'table.md').read_text().replace(str(out_dir), 'OUT')
    return [line for line in table.splitlines() if not line.startswith('Wall time:')]


def test_killed_worker_costs_nothing(cluster, pool_results, tmp_path):
    pool_runs, _, pool_table = pool_results
    outcome = {}

    def reproduce_on_cluster():
        outcome['status'] = main(QUICK_ARGS + ['--scheduler', cluster.scheduler_address,
                                               '--out', str(tmp_path)])

    with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        sweeping = threading.Thread(target=reproduce_on_cluster)
        sweeping.start()
        killed_key = _kill_worker_running(client, 'S4', sweeping)   # seconds long, unlike Q
        sweeping.join()
        assert killed_key is not None
        assert _times_started(client, killed_key) >= 2     # rescheduled, not lost
    assert outcome['status'] == 0
    assert _results(tmp_path)[0] == pool_runs
    assert _table(tmp_path) == pool_table


def _free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def _start_cluster(spawn, port, folder):
    """A `dask scheduler` on 127.0.0.1:port and one `dask worker`, each its own process."""
    scheduler_file = folder / 'scheduler.json'
    scheduler_file.unlink(missing_ok=True)
    address = f'tcp://127.0.0.1:{port}'
    scheduler = spawn([sys.executable, '-m', 'distributed.cli.dask_scheduler',
                       '--host', '127.0.0.1', '--port', str(port), '--no-dashboard',
                       '--dashboard-address', '127.0.0.1:0',      # its HTTP server
                       '--scheduler-file', str(scheduler_file)],
                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while not scheduler_file.exists():
        assert scheduler.poll() is None, 'the scheduler did not start'
        time.sleep(0.05)
    worker = spawn([sys.executable, '-m', 'distributed.cli.dask_worker', address,
                    '--host', '127.0.0.1', '--nworkers', '1', '--nthreads', '1',
                    '--no-nanny', '--no-dashboard', '--dashboard-address', '127.0.0.1:0'],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return address, scheduler, worker


def test_a_lost_scheduler_is_named_and_the_rerun_resumes(spawn, tmp_path):
    port = _free_port()
    address, scheduler, worker = _start_cluster(spawn, port, tmp_path)
    out = tmp_path / 'out'
    argv = [sys.executable, '-m', 'snn_nav.cli', 'reproduce', '--quick', '--seeds', '1',
            '--methods', 'S4', '--scenarios', '1', '2', '--scheduler', address, '--out', str(out)]
    sweeping = spawn(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while not list((out / 'sessions').glob('*.json')) and sweeping.poll() is None:
        time.sleep(0.02)
    scheduler.kill()
    _, error = sweeping.communicate(timeout=60)
    assert sweeping.returncode == 2, error
    assert error.splitlines()[-1] == (f'snn-nav reproduce: lost the Dask scheduler at {address}; '
                                      f'runs that finished are kept: resume with the same '
                                      f'command once it is back')
    assert 'Traceback' not in error
    assert len(list((out / 'sessions').glob('*.json'))) == 1
    worker.kill()                # it would leave after its session under way, which is lost
    worker.wait()

    _start_cluster(spawn, port, tmp_path)
    rerun = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                           timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert 'resumed 1 of 2 sessions' in rerun.stderr
    assert len(_results(out)[0]) == 2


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

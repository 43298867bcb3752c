"""Run many sessions at once: in this process, on a local process pool, or on a Dask cluster.

A session is a pure function of its spec (its seed fixes every random draw), so where it
runs changes nothing: the same specs give the same results everywhere. On a Dask cluster
the scheduler reschedules the runs of a worker that dies (up to
`distributed.scheduler.allowed-failures` times per run), so no run is lost or repeated
in the results.
"""
import concurrent.futures
import contextlib
import inspect
import multiprocessing
import sys
import uuid

from tqdm import tqdm

CONNECT_TIMEOUT_S = 3
REQUIRED_KEYS = ('method', 'scenario', 'seed')


class SweepError(RuntimeError):
    """A sweep that cannot run or finish; the message says which run or which address."""


def run_spec(spec):
    """One session, quietly: the sweep draws its own progress bar over all runs."""
    from snn_nav.experiments.session import run_session
    return run_session(**{**spec, 'progress': False})


def spec_label(spec):
    return f"{spec.get('method')} scenario {spec.get('scenario')} seed {spec.get('seed')}"


def task_key(spec, batch, index):
    """A Dask key that names the run ('snn-nav-S4-scenario-1-seed-0-<batch>-<index>')."""
    return f"snn-nav-{spec_label(spec).replace(' ', '-')}-{batch}-{index}"


def check_specs(specs):
    """The specs as a list of dicts, or ValueError naming the first bad one."""
    from snn_nav.experiments.session import run_session
    allowed = set(inspect.signature(run_session).parameters)
    specs = list(specs)
    for index, spec in enumerate(specs):
        if not isinstance(spec, dict):
            raise ValueError(f'spec {index}: expected a dict of run_session arguments, '
                             f'got {type(spec).__name__}')
        unknown = sorted(set(spec) - allowed)
        if unknown:
            raise ValueError(f'spec {index} ({spec_label(spec)}): unknown keys {unknown}; '
                             f'run_session takes {sorted(allowed)}')
        missing = [key for key in REQUIRED_KEYS if key not in spec]
        if missing:
            raise ValueError(f'spec {index}: missing keys {missing}')
    return specs


def _progress_bar(total, progress):
    return tqdm(total=total, desc='runs', unit='run', file=sys.stderr, disable=not progress)


class InProcess:
    """One run after another in this process (workers=1: no pool to start)."""

    def map(self, specs, progress=True):
        results = []
        with _progress_bar(len(specs), progress) as bar:
            for spec in specs:
                results.append(_checked(spec, lambda: run_spec(spec)))
                bar.update()
        return results

    def close(self):
        """Nothing to release: no processes were started."""


def _checked(spec, result):
    """`result()` (a run's outcome), with a failure named by the run's spec."""
    try:
        return result()
    except Exception as error:
        raise SweepError(f'run {spec_label(spec)} failed: {error}') from error


class LocalPool:
    """A pool of fresh ('spawn') processes, as alike to Dask workers as one host allows."""

    def __init__(self, workers):
        context = multiprocessing.get_context('spawn')
        self.executor = concurrent.futures.ProcessPoolExecutor(workers, mp_context=context)

    def map(self, specs, progress=True):
        futures = [self.executor.submit(run_spec, spec) for spec in specs]
        with _progress_bar(len(specs), progress) as bar:
            for _ in concurrent.futures.as_completed(futures):
                bar.update()
        return [_checked(spec, future.result) for spec, future in zip(specs, futures)]

    def close(self):
        self.executor.shutdown(cancel_futures=True)


class DaskCluster:
    """Runs sent to a running `dask scheduler`; its workers need this snn_nav installed."""

    def __init__(self, address):
        from distributed import Client
        try:
            self.client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as error:
            raise SweepError(
                f'cannot reach the Dask scheduler at {address!r} within '
                f'{CONNECT_TIMEOUT_S} s ({error}); start one with `dask scheduler` '
                f'(see docs/scaling.md) or leave out --scheduler to run locally') from None
        if not self.client.scheduler_info()['workers']:
            print(f'sweep: the scheduler at {address} has no workers yet; runs wait '
                  f'for `dask worker {address}`', file=sys.stderr)

    def map(self, specs, progress=True):
        from distributed import as_completed
        batch = uuid.uuid4().hex[:8]
        futures = [self.client.submit(run_spec, spec, pure=False, key=task_key(spec, batch, index))
                   for index, spec in enumerate(specs)]
        try:
            with _progress_bar(len(specs), progress) as bar:
                for _ in as_completed(futures, loop=self.client.loop):
                    bar.update()
            return [_checked(spec, future.result) for spec, future in zip(specs, futures)]
        finally:
            self.client.cancel(futures)

    def close(self):
        self.client.close()


@contextlib.contextmanager
def runner(workers=1, scheduler=None):
    """Where runs execute: Dask at `scheduler` if given, else a pool of `workers`."""
    if scheduler is not None:
        place = DaskCluster(scheduler)
    elif not isinstance(workers, int) or workers < 1:
        raise ValueError(f'workers: expected an integer >= 1, got {workers!r}')
    elif workers == 1:
        place = InProcess()
    else:
        place = LocalPool(workers)
    try:
        yield place
    finally:
        place.close()


def run_many(specs, workers=1, scheduler=None, progress=True):
    """Every spec (a dict of run_session arguments) run once; results in the order of specs.

    `scheduler` is a Dask scheduler address ('tcp://host:8786'); then `workers` is the
    cluster's business and ignored here.
    """
    specs = check_specs(specs)
    with runner(workers, scheduler) as place:
        return place.map(specs, progress)

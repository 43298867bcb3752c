"""scheduling.schedule_threads: a node's threads as it asks, by default as they are (no ROS)."""
import json
import os
import subprocess
import sys

import pytest

from snn_nav.ros.scheduling import Role, schedule_threads

# Starts a thread (as Fast DDS does in rclpy.init and the node's construction) and one
# before that (as numpy's do at import), schedules as a node of the role would, and
# reports the policies of both threads and of the caller, the executor thread.
PROBE = '''
import json, os, sys, threading
from snn_nav.ros.scheduling import Role, schedule_threads, thread_ids
def thread():
    started = threading.Event()
    worker = threading.Thread(target=lambda: started.set() or threading.Event().wait(),
                              daemon=True)
    worker.start()
    started.wait()
    return worker.native_id
before = thread()
threads = thread_ids()
started = thread()
schedule_threads(sys.argv[1], Role[sys.argv[2]], thread_ids() - threads)
print(json.dumps({'before': os.sched_getscheduler(before),
                  'started': os.sched_getscheduler(started),
                  'caller': os.sched_getscheduler(0)}))
'''
NORMAL = {'before': os.SCHED_OTHER, 'started': os.SCHED_OTHER, 'caller': os.SCHED_OTHER}


def policies(thread_scheduling, role, preexec_fn=None):
    run = subprocess.run([sys.executable, '-c', PROBE, thread_scheduling, role.name],
                         capture_output=True, text=True, timeout=60, preexec_fn=preexec_fn)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def _one_cpu():
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


@pytest.mark.parametrize('role', list(Role))
@pytest.mark.parametrize('preexec_fn', [None, _one_cpu], ids=['all-cpus', 'one-cpu'])
def test_by_default_a_node_leaves_every_thread_as_it_is(role, preexec_fn):
    assert policies('inherit', role, preexec_fn) == NORMAL


def test_a_stepper_runs_its_threads_batch_and_keeps_its_own_thread_normal():
    assert policies('loop_roles', Role.STEPPER) == {**NORMAL, 'started': os.SCHED_BATCH}


def test_a_side_node_runs_batch_altogether_but_for_threads_it_did_not_start():
    assert policies('loop_roles', Role.SIDE) == {**NORMAL, 'started': os.SCHED_BATCH,
                                                 'caller': os.SCHED_BATCH}


def test_a_loop_node_is_left_as_it_is():
    if len(os.sched_getaffinity(0)) == 1:
        pytest.skip('one CPU here: a loop node is alone on it')
    assert policies('loop_roles', Role.LOOP) == NORMAL


def test_a_loop_node_alone_on_a_cpu_runs_its_threads_batch():
    assert policies('loop_roles', Role.LOOP, preexec_fn=_one_cpu) == {
        **NORMAL, 'started': os.SCHED_BATCH}


def _fifo():
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))


def test_under_sched_fifo_nothing_changes():
    try:
        probe = policies('loop_roles', Role.SIDE, preexec_fn=_fifo)
    except subprocess.SubprocessError:
        pytest.skip('SCHED_FIFO is not permitted here')
    assert probe == dict.fromkeys(NORMAL, os.SCHED_FIFO)


def test_an_unknown_scheduling_is_named():
    with pytest.raises(ValueError, match="parameter thread_scheduling must be one of "
                                         r"\('inherit', 'loop_roles'\), got 'batch'"):
        schedule_threads('batch', Role.SIDE, set())

"""scheduling.scheduled_as: which threads of a node start SCHED_BATCH (no ROS here)."""
import json
import os
import subprocess
import sys

import pytest

from snn_nav.ros.scheduling import Role

# Starts a thread inside the block (as Fast DDS does in rclpy.init and the node's
# construction) and reports the policies of that thread and of the caller afterwards.
PROBE = '''
import json, os, sys, threading
from snn_nav.ros.scheduling import Role, scheduled_as
started = {}
def report():
    started['policy'] = os.sched_getscheduler(0)
with scheduled_as(Role[sys.argv[1]]):
    thread = threading.Thread(target=report)
    thread.start()
    thread.join()
print(json.dumps({'started': started['policy'], 'caller': os.sched_getscheduler(0)}))
'''


def policies(role, preexec_fn=None):
    run = subprocess.run([sys.executable, '-c', PROBE, role.name], capture_output=True,
                         text=True, timeout=60, preexec_fn=preexec_fn)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def test_a_stepper_starts_its_threads_batch_and_keeps_its_own_thread_normal():
    assert policies(Role.STEPPER) == {'started': os.SCHED_BATCH, 'caller': os.SCHED_OTHER}


def test_a_side_node_runs_batch_altogether():
    assert policies(Role.SIDE) == {'started': os.SCHED_BATCH, 'caller': os.SCHED_BATCH}


def test_a_loop_node_is_left_as_it_is():
    if len(os.sched_getaffinity(0)) == 1:
        pytest.skip('one CPU here: a loop node is alone on it')
    assert policies(Role.LOOP) == {'started': os.SCHED_OTHER, 'caller': os.SCHED_OTHER}


def _one_cpu():
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def test_a_loop_node_alone_on_a_cpu_starts_its_threads_batch():
    assert policies(Role.LOOP, preexec_fn=_one_cpu) == {'started': os.SCHED_BATCH,
                                                       'caller': os.SCHED_OTHER}


def _fifo():
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))


def test_under_sched_fifo_nothing_changes():
    try:
        probe = policies(Role.SIDE, preexec_fn=_fifo)
    except subprocess.SubprocessError:
        pytest.skip('SCHED_FIFO is not permitted here')
    assert probe == {'started': os.SCHED_FIFO, 'caller': os.SCHED_FIFO}

"""Whole sessions over ROS: the launcher, the conductor, and trajectories equal to one process."""
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest

from snn_nav.experiment import Session

STEP_LIMIT = 25
SHORT_STEP_LIMIT = 10       # S1-S3: the same plumbing as S4, other networks and rules
SLOW_STEP_LIMIT = 6         # 0.6 s per reward: a few steps make the point


def launcher(method, out, *extra, learn=2, test=1, step_limit=STEP_LIMIT):
    return [sys.executable, '-m', 'snn_nav.launch', '--method', method, '--scenario', '1',
            '--seed', '3', '--learn', str(learn), '--test', str(test), '--out', str(out),
            '--step-limit', str(step_limit), *extra]


def in_process(method, learn, test, step_limit, tmp_path):
    """The same session in one process (step limit shortened the same way)."""
    session = Session(method, '1', 3)
    session.world.step_limit = step_limit
    result = session.run(learn, test, progress=False)
    session.learner.agent.save(tmp_path / 'in_process.npz')
    return result


def assert_same_agents(path_a, path_b):
    with np.load(path_a) as a, np.load(path_b) as b:
        assert sorted(a.files) == sorted(b.files)
        for name in a.files:
            assert np.array_equal(a[name], b[name]), name


@pytest.mark.parametrize('method,extra', [('Q', ()), ('S1', ()), ('S2', ()), ('S3', ()),
                                          ('S4', ()), ('S4', ('--reward-latency-s', '0.6'))],
                         ids=['Q', 'S1', 'S2', 'S3', 'S4', 'S4-slow-reward'])
def test_ros_session_follows_the_in_process_trajectory(ros_domain, spawn, tmp_path, method,
                                                       extra):
    learn, test = (3, 1) if method == 'Q' else (1, 0) if extra else (1, 1)
    step_limit = SLOW_STEP_LIMIT if extra else STEP_LIMIT if method in ('Q', 'S4') \
        else SHORT_STEP_LIMIT
    out = tmp_path / 'ros'
    argv = launcher(method, out, *extra, learn=learn, test=test, step_limit=step_limit)
    process = spawn(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log, _ = process.communicate(timeout=240)
    assert process.returncode == 0, log
    ros = json.loads((out / 'result.json').read_text())
    expected = in_process(method, learn, test, step_limit, tmp_path)
    assert [t['phase'] for t in ros['trials']] == ['learning'] * learn + ['testing'] * test
    assert ros == expected          # outcomes, steps, steering moves and every pose
    assert_same_agents(out / 'agent.npz', tmp_path / 'in_process.npz')
    assert json.loads((out / 'timing.json').read_text())['session_wall_s'] > 0


def test_a_dead_node_stops_the_stack_and_is_named(ros_domain, spawn, tmp_path):
    process = spawn(launcher('Q', tmp_path / 'ros', learn=100000, test=0),
                    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    pids, lines = {}, []
    for line in process.stderr:
        lines.append(line)
        started = re.search(r'started (\w+) \(pid (\d+)\)', line)
        if started:
            pids[started.group(1)] = int(started.group(2))
        if 'trial 2/100000' in line:
            break
    assert set(pids) == {'sim', 'qlearning', 'conductor'}, ''.join(lines)
    subprocess.run(['kill', '-KILL', str(pids['qlearning'])], check=True)
    rest = process.stderr.read()
    process.wait(timeout=60)
    assert process.returncode != 0
    assert "node 'qlearning' exited with code -9; stopping the stack" in rest
    assert 'did not stop cleanly' not in rest       # the sim and conductor took Ctrl-C
    time.sleep(0.2)
    for name, pid in pids.items():
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)

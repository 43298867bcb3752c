"""Stopping never prints a traceback: a stack stopped in the middle of its steps, again and
again, by Ctrl-C to the launcher or by a node that ends, leaves quiet logs.

The Q-learning loop runs flat out, so a stop lands inside some node's callback most of
the time (with rclpy's own signal handlers, 1 stop in 4 made the sim log "[FATAL]
Exception in 'subscriptions' callback ... publisher's context is invalid").
"""
import re
import signal
import subprocess
import sys

ROUNDS = 8
NOISE = ('Traceback', '[FATAL]', '[ERROR]', 'Error occurred at', 'context is invalid',
         'did not stop cleanly')


def launcher(out):
    return [sys.executable, '-m', 'snn_nav.ros.launch', '--method', 'Q', '--scenario', '1',
            '--seed', '5', '--learn', '100000', '--test', '0', '--out', str(out),
            '--no-graph-check']


def run_and_stop(spawn, out, target):
    """Start the stack, and once trial 2 has ended stop `target` ('launcher' or a node's
    name) with SIGINT; (the launcher's exit code, its whole log)."""
    process = spawn(launcher(out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines, pids = [], {}
    for line in process.stderr:
        lines.append(line)
        started = re.search(r'started (\w+) \(pid (\d+)\)', line)
        if started:
            pids[started.group(1)] = int(started.group(2))
        ended = re.search(r'\[conductor\]: trial (\d+)/', line)
        if ended and int(ended.group(1)) >= 2:
            break
    if target == 'launcher':
        process.send_signal(signal.SIGINT)
    else:
        subprocess.run(['kill', '-INT', str(pids[target])], check=True)
    rest = process.stderr.read()
    process.wait(timeout=60)
    return process.returncode, ''.join(lines) + rest


def test_a_stack_stopped_mid_step_logs_no_traceback(ros_domain, spawn, tmp_path):
    for round_index in range(ROUNDS):
        target = ('launcher', 'qlearning')[round_index % 2]
        code, log = run_and_stop(spawn, tmp_path / f'round{round_index}', target)
        if target == 'launcher':
            assert code == 130 and 'SIGINT; stopping the stack' in log, log
        else:                        # a node that ends before the conductor stops the stack
            assert code == 1 and "node 'qlearning' exited with code 0" in log, log
        noisy = [line for line in log.splitlines() if any(mark in line for mark in NOISE)]
        assert noisy == [], f'round {round_index} (stopped {target}):\n{log}'
        reported = [int(n) for n in re.findall(r'\[conductor\]: trial (\d+)/', log)]
        assert reported == list(range(1, len(reported) + 1)), log    # each trial once

"""Online learning on the test base, over ROS, faster than real time: a benchmark, not a test.

For each seed, S4x learns online on the test base (tests/diff_drive_base.py, world 'lab')
through run_robot.py at 10 steps/s and 1.5 m/s (the trained 0.15 m per step, 10 times
faster than real time), from scratch and from a scenario-1 checkpoint (trained in one
process as `snn-nav run --method S4x --scenario 1 --seed S` trains it: its 20 learning
trials). Then the agent it learned is deployed with learning off for the test trials,
each run on a fresh base from the same start. Each run is recorded, and its contacts
are the base's own count (`contacts`, from the bag). Prints a Markdown table
(docs/results.md) and writes DIR/robot_learning.json: every trial's outcome, per seed
and start.

  .venv/bin/python -m snn_nav.isolation -- .venv/bin/python tests/robot_learning_bench.py \\
      --seeds 0 1 2 3 4 --out runs/robot_learning
"""
import argparse
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

from rclpy.serialization import deserialize_message
from std_msgs.msg import UInt32

from diff_drive_base import command as base_command
from snn_nav import isolation
from snn_nav.bags.reader import read_bag
from snn_nav.experiments.session import run_session

ROOT = Path(__file__).resolve().parents[1]
BRIDGE_PARAMS = """robot_bridge:
  ros__parameters:
    robot_radius_m: 0.105
    stop_distance_m: 0.15
    answer_timeout_s: 0.3
    command_rate_hz: 50.0
"""
WORLD = 'lab'
GOALS = '3.2,0 0.5,-1.5'        # in the lab's odom frame: past a box and back to the side
GOAL_RADIUS_M = 0.25            # docs/results.md's figures were measured with it
RUN_TIMEOUT_S = 1800


def run_on_base(out, run_args):
    """run_robot.py beside a fresh test base; (result.json, contacts, log)."""
    base = subprocess.Popen(base_command(sys.executable, world=WORLD),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        launcher = subprocess.run(
            [sys.executable, str(ROOT / 'launch_scripts' / 'run_robot.py'), '--method', 'S4x',
             '--goals', GOALS, '--out', str(out), '--rate-hz', '10', '--speed-m-s', '1.5',
             '--step-limit', '300', '--goal-radius-m', str(GOAL_RADIUS_M),
             '--bridge-params', str(out.parent / 'bridge.yaml'),
             '--record', str(out / 'run.mcap'), *run_args],
            capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    finally:
        base.send_signal(signal.SIGINT)
        base.wait(timeout=30)
    if launcher.returncode != 0:
        raise SystemExit(f'run_robot.py failed ({launcher.returncode}):\n{launcher.stderr}')
    contacts = [deserialize_message(message.data, UInt32).data
                for message in read_bag(out / 'run.mcap', ('/contacts',)).of('/contacts')]
    return json.loads((out / 'result.json').read_text()), max(contacts, default=0)


def session(seed, start, n_learn, n_test, out):
    """One seed and start: learning trials on the base, then testing trials."""
    out.mkdir(parents=True, exist_ok=True)
    (out / 'bridge.yaml').write_text(BRIDGE_PARAMS)
    start_args = []
    if start == 'checkpoint':
        run_session('S4x', '1', seed, n_test=0, progress=False, out_dir=out / 'scenario1')
        start_args = ['--checkpoint', str(out / 'scenario1' / 'agent.npz')]
    learned, learn_contacts = run_on_base(out / 'learning', ['--seed', str(seed), '--trials',
                                                             str(n_learn), *start_args])
    tested, test_contacts = run_on_base(out / 'testing', [
        '--seed', str(seed), '--trials', str(n_test), '--no-learning',
        '--checkpoint', str(out / 'learning' / 'agent.npz')])
    return {'seed': seed, 'start': start,
            'learning': [trial['outcome'] for trial in learned['trials']],
            'testing': [trial['outcome'] for trial in tested['trials']],
            'contacts_learning': learn_contacts, 'contacts_testing': test_contacts}


def share(outcomes):
    return sum(outcome == 'arrival' for outcome in outcomes) / len(outcomes) if outcomes else 0.0


def table(rows):
    lines = ['| start | seed | arrivals, learning trials 1-10 | 11-20 | testing | contacts '
             '(learning / testing) |', '|---|---|---|---|---|---|']
    for row in rows:
        learning = row['learning']
        lines.append(f"| {row['start']} | {row['seed']} | {share(learning[:10]):.0%} | "
                     f"{share(learning[10:]):.0%} | {share(row['testing']):.0%} | "
                     f"{row['contacts_learning']} / {row['contacts_testing']} |")
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='robot_learning_bench', description=__doc__.split(
        '\n')[0])
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2, 3, 4])
    parser.add_argument('--starts', nargs='+', choices=('scratch', 'checkpoint'),
                        default=['scratch', 'checkpoint'])
    parser.add_argument('--learn', type=int, default=20, help='learning trials on the base')
    parser.add_argument('--test', type=int, default=10, help='testing trials after them')
    parser.add_argument('--out', default='runs/robot_learning')
    args = parser.parse_args(argv)
    if os.environ.get(isolation.INSIDE_MARK) != '1':
        parser.error('run it inside a loopback-only namespace: python -m snn_nav.isolation '
                     '-- python tests/robot_learning_bench.py ...')
    out = Path(args.out)
    rows = []
    for seed in args.seeds:
        for start in args.starts:
            rows.append(session(seed, start, args.learn, args.test, out / f'{start}_seed{seed}'))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
            (out / 'robot_learning.json').write_text(json.dumps(rows))
    print(table(rows))
    return 0


if __name__ == '__main__':
    sys.exit(main())

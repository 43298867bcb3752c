"""Start one session's ROS stack, supervise it, stop it cleanly: a plain Python launcher.

(No `launch` package exists as a wheel.) Each node runs as its own process with its
parameter file from config/ and the session's values on top. The launcher owns their
lifetimes: when the conductor finishes, the rest is stopped one node at a time
(SIGINT, then SIGTERM, then SIGKILL, each after a grace period) and its exit code
returned; when any other node dies first, the rest is stopped and the launcher exits
non-zero naming it.
--isolated re-runs the whole stack in a fresh loopback-only network namespace.
--realtime-priority runs the stack under SCHED_FIFO, as real-time ROS 2 control loops
run: on a machine with fewer cores than nodes, a node woken by a message then waits
for a free core instead of preempting the sim in the middle of its step's publishes.
--controller-cpu gives the controller a CPU of its own (the other nodes share the
rest): its window then runs as undisturbed as the one-process loop's does.
--thread-scheduling loop_roles asks every node to schedule its threads by its role in
the loop (its `thread_scheduling` parameter; snn_nav/ros/scheduling.py); by default
they leave their scheduling as it is.
--beside CMD runs a shell command beside the stack, once its nodes are started: in the
same namespace, with the same environment (ROS_DOMAIN_ID and all) and this Python's
scripts first on PATH, so `--isolated --beside 'snn-nav topic hz /odom'` watches a
stack no other process can see. Its end does not stop the stack; the stack's end
stops it (first, as it would stop a node).
"""
import argparse
import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from sim_node.scenario import load_scenario
from snn_nav import isolation
from snn_nav.cli import add_session_arguments
from snn_nav.experiments.session import session_phases
from snn_nav.ros.scheduling import INHERIT, THREAD_SCHEDULINGS
from snn_nav.wire.messages import controller_node_name

NODE_MODULES = {
    'sim': 'sim_node.node', 'reward': 'snn_nav.ros.nodes.reward',
    'snn_controller': 'snn_nav.ros.nodes.controller', 'qlearning': 'snn_nav.ros.nodes.qlearning',
    'conductor': 'snn_nav.ros.nodes.conductor', 'recorder': 'snn_nav.ros.nodes.recorder',
}
PARAMS_FILES = {'sim': 'sim_node.yaml', 'reward': 'reward_node.yaml',
                'snn_controller': 'snn_controller_node.yaml',
                'qlearning': 'qlearning_node.yaml', 'conductor': 'conductor_node.yaml'}
STOP_GRACE_S = 10.0
GOODBYE_SETTLE_S = 0.1      # for the nodes still up to handle a stopped node's goodbye
POLL_S = 0.05
PR_SET_PDEATHSIG = 1        # linux/prctl.h


def config_dir():
    """config/ of the source tree, else share/snn_nav/config of an installed package."""
    source = Path(__file__).resolve().parents[2] / 'config'
    if source.is_dir():
        return source
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('snn_nav')) / 'config'


def first_trial_settings(method, scenario, n_learn, n_test):
    """(start schedule, learning) of the session's first trial: what the stack starts with."""
    for _, count, schedule, learning in session_phases(load_scenario(scenario), method,
                                                       n_learn, n_test):
        if count:
            return schedule, learning
    return 'random', True


def ros_value(value):
    """A -p value that ROS parses back to the same type (strings quoted: '1' stays text)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return str(value)


def node_command(name, params, extra_args=()):
    """argv of node `name` with its parameter file and `params` on top."""
    argv = [sys.executable, '-m', NODE_MODULES[name], *extra_args, '--ros-args']
    if name in PARAMS_FILES:
        argv += ['--params-file', str(config_dir() / PARAMS_FILES[name])]
    for key, value in params.items():
        argv += ['-p', f'{key}:={ros_value(value)}']
    return argv


def stack_commands(args):
    """{node name: argv} of the whole stack for one session."""
    out = Path(args.out)
    schedule, learning = first_trial_settings(args.method, args.scenario, args.learn, args.test)
    scheduling = {'thread_scheduling': args.thread_scheduling}       # every node's
    common = {**scheduling, 'seed': args.seed, 'control_period_s': args.control_period_s}
    config = {'config': str(Path(args.config).resolve())} if args.config else {}
    controller = controller_node_name(args.method)
    controller_params = {**common, **config, 'learning': learning,
                         'checkpoint': str(out / 'agent.npz')}
    if args.method != 'Q':
        controller_params['method'] = args.method
    commands = {
        'sim': node_command('sim', {**common, 'scenario': args.scenario, 'paused': True,
                                    'start_schedule': schedule, 'auto_reset': False,
                                    'step_limit': args.step_limit}),
        controller: node_command(controller, controller_params),
        'conductor': node_command('conductor', {
            **common, **config, 'method': args.method, 'scenario': args.scenario,
            'learn': -1 if args.learn is None else args.learn,
            'test': -1 if args.test is None else args.test, 'out': str(out),
            'recorder': 'recorder' if args.record else ''}),
    }
    if args.method != 'Q':
        commands['reward'] = node_command('reward', {
            **scheduling, **config, 'method': args.method,
            'added_latency_s': args.reward_latency_s})
    if args.record:
        commands['recorder'] = node_command('recorder', scheduling, ['--output', args.record])
    return commands


def stop(processes, names):
    """Stop the running processes one at a time, in `names` order: SIGINT, then SIGTERM,
    then SIGKILL, each after a grace period; the next one only once this one has exited
    and the others have had GOODBYE_SETTLE_S to handle its goodbye. Returns {name: exit
    code} of those that were still running.

    One at a time because a Fast DDS 2.14 participant destroyed while it handles another
    participant's goodbye can deadlock (CONTRIBUTING.md): stopped together, two nodes
    would each destroy theirs while the other's goodbye comes in.
    """
    codes = {}
    for name in names:
        process = processes[name]
        if process.poll() is not None:
            continue
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(process.pid, sig)
            except ProcessLookupError:
                pass
            try:
                process.wait(STOP_GRACE_S)
                break
            except subprocess.TimeoutExpired:
                pass
        codes[name] = process.wait()
        time.sleep(GOODBYE_SETTLE_S)
    return codes


class Stopped(Exception):
    """SIGINT or SIGTERM reached the launcher."""


def _raise_stopped(signum, frame):
    raise Stopped(signal.Signals(signum).name)


def _die_with_launcher():
    """In the child: get SIGTERM if the launcher dies, even by SIGKILL (Linux)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


@contextlib.contextmanager
def realtime_scheduling(priority):
    """Run the block with this process (and every process it starts) under SCHED_FIFO
    at `priority` (0: as it is); yields whether it is. Not permitted here: a warning,
    and normal scheduling."""
    if not priority:
        yield False
        return
    low, high = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
    if not low <= priority <= high:
        raise SystemExit(f'run_experiment: --realtime-priority must be {low}..{high} '
                         f'(or 0: normal scheduling), got {priority}')
    policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError:
        print(f'run_experiment: --realtime-priority {priority} is not permitted here (it '
              'needs root, CAP_SYS_NICE or an rtprio limit); running with normal scheduling',
              file=sys.stderr)
        yield False
        return
    try:
        yield True
    finally:
        os.sched_setscheduler(0, policy, param)


def wait_for_end(processes, finisher, beside=()):
    """Block until `finisher` exits 0 (-> 0) or any node exits otherwise (-> non-zero);
    a `beside` command (a name of `processes`) that ends is only reported."""
    watched = set(beside)
    while True:
        for name, process in processes.items():
            code = process.poll()
            if code is None:
                continue
            if name in beside:
                if name in watched:
                    watched.discard(name)
                    print(f'run_experiment: {name} exited with code {code}', file=sys.stderr,
                          flush=True)
                continue
            if name == finisher and code == 0:
                return 0
            print(f'run_experiment: node {name!r} exited with code {code}; stopping the stack',
                  file=sys.stderr, flush=True)
            return code if code > 0 else 1
        time.sleep(POLL_S)


def cpu_sets(names, controller, controller_cpu):
    """{node name: CPUs it may run on}: node `controller` alone on `controller_cpu`, the
    others on the remaining CPUs of this process; {} for None (no pinning)."""
    if controller_cpu is None:
        return {}
    allowed = os.sched_getaffinity(0)
    others = allowed - {controller_cpu}
    if controller_cpu not in allowed or not others:
        raise SystemExit(f'run_experiment: --controller-cpu must be one of CPUs '
                         f'{sorted(allowed)} and leave another for the other nodes, '
                         f'got {controller_cpu}')
    return {name: {controller_cpu} if name == controller else others for name in names}


def _starter(cpus):
    """preexec_fn of a node: it dies with the launcher, on `cpus` if given."""
    def start():
        _die_with_launcher()
        if cpus:
            os.sched_setaffinity(0, cpus)
    return start


def beside_environment():
    """The stack's environment with this Python's scripts (snn-nav, recorder_node) first
    on PATH, for the commands run beside it."""
    env = dict(os.environ)
    env['PATH'] = os.pathsep.join(filter(None, (str(Path(sys.executable).parent),
                                                env.get('PATH'))))
    return env


def supervise(commands, finisher='conductor', last=('recorder',), cpus=None, beside=()):
    """Run every command until `finisher` exits or another one dies; the exit code.
    cpus: {node name: CPUs} for the nodes to pin (cpu_sets). beside: shell commands to
    run beside the nodes once they are started (their end is only reported).

    Whatever happens, every process started is stopped before this returns (the beside
    commands first); a node that does not stop cleanly on SIGINT is named.
    """
    cpus = cpus or {}
    processes = {}
    besides = [f'beside command {command!r}' for command in beside]
    order = besides + [name for name in commands if name not in last] + \
        [n for n in last if n in commands]
    code = 1
    # Explicit handlers: a launcher started in the background inherits SIGINT ignored.
    previous = {sig: signal.signal(sig, _raise_stopped) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        for name, argv in commands.items():
            processes[name] = subprocess.Popen(argv, start_new_session=True,
                                               preexec_fn=_starter(cpus.get(name)))
            print(f'run_experiment: started {name} (pid {processes[name].pid})', file=sys.stderr,
                  flush=True)
        for name, command in zip(besides, beside):
            processes[name] = subprocess.Popen(['bash', '-c', command], start_new_session=True,
                                               env=beside_environment(),
                                               preexec_fn=_die_with_launcher)
            print(f'run_experiment: started {name} (pid {processes[name].pid})',
                  file=sys.stderr, flush=True)
        code = wait_for_end(processes, finisher, besides)
    except Stopped as signame:
        print(f'run_experiment: {signame}; stopping the stack', file=sys.stderr)
        code = 130
    finally:
        for sig in previous:             # a second Ctrl-C must not cut the clean-up short
            signal.signal(sig, signal.SIG_IGN)
        stopped = stop(processes, [name for name in order if name in processes])
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for name, stop_code in stopped.items():
            if name in besides:
                print(f'run_experiment: stopped {name} (exit {stop_code})', file=sys.stderr)
            elif stop_code != 0:
                print(f'run_experiment: node {name!r} did not stop cleanly (exit {stop_code})',
                      file=sys.stderr)
    return code


def run_forwarding_signals(argv, env):
    """Run argv (the launcher inside a namespace), passing SIGINT/SIGTERM on to it."""
    process = subprocess.Popen(argv, env=env, preexec_fn=_die_with_launcher)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: process.send_signal(signum))
    return process.wait()


def build_parser():
    parser = argparse.ArgumentParser(
        prog='run_experiment', description='One learning + testing session over ROS 2 '
        '(the same result.json as `snn-nav run`).')
    add_session_arguments(parser, 'runs/ros-latest')
    parser.add_argument('--record', metavar='FILE.mcap', help='record every topic to a bag')
    parser.add_argument('--isolated', action='store_true',
                        help='run the stack in a fresh loopback-only network namespace')
    parser.add_argument('--step-limit', type=int, default=400,
                        help='control steps before a trial times out')
    parser.add_argument('--control-period-s', type=float, default=1.0,
                        help='sim time of one control step (s)')
    parser.add_argument('--reward-latency-s', type=float, default=0.0,
                        help='delay the reward node adds per step (lockstep fault injection)')
    parser.add_argument('--realtime-priority', type=int, default=0, metavar='PRIO',
                        help='run every node under SCHED_FIFO at PRIO (needs root or an '
                        'rtprio limit; 0, the default: normal scheduling)')
    parser.add_argument('--controller-cpu', type=int, metavar='CPU',
                        help='pin the controller to CPU and the other nodes to the other '
                        'CPUs (default: no pinning)')
    parser.add_argument('--beside', action='append', default=[], metavar='CMD',
                        help='a shell command to run beside the stack, in its namespace and '
                        'environment (e.g. \'snn-nav topic hz /odom\'); stopped with it; '
                        'repeatable')
    parser.add_argument('--thread-scheduling', choices=THREAD_SCHEDULINGS, default=INHERIT,
                        help='every node\'s thread_scheduling parameter: loop_roles runs the '
                        'threads that must not preempt the lockstep loop SCHED_BATCH (default: '
                        'inherit, every thread as the launcher started it)')
    return parser


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    if args.isolated and os.environ.get(isolation.INSIDE_MARK) != '1':
        inner = [sys.executable, '-m', 'snn_nav.ros.launch',
                 *[arg for arg in argv if arg != '--isolated']]
        return run_forwarding_signals(isolation.isolated_command(inner), isolation.isolated_env())
    commands = stack_commands(args)
    cpus = cpu_sets(commands, controller_node_name(args.method),
                    args.controller_cpu)                   # refused before out/ is touched
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / 'agent.npz').unlink(missing_ok=True)
    with realtime_scheduling(args.realtime_priority):
        return supervise(commands, cpus=cpus, beside=args.beside)


if __name__ == '__main__':
    sys.exit(main())

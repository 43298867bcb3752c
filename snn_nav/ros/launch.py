"""run_experiment.py: one session in the simulator over ROS 2 (sim, controller, reward
node, conductor, optionally the recorder), with the same result.json as `snn-nav run`.

This module knows what a simulated session starts and with which parameters; starting,
supervising and stopping the stack, and the options of the stack as a whole, are the
launchers' core (snn_nav.ros.supervisor), which run_robot.py uses too.
"""
import argparse
import shutil
import sys
from pathlib import Path

from sim_node.scenario import load_scenario
from snn_nav.cli import add_session_arguments
from snn_nav.experiments.session import load_agent, session_phases
from snn_nav.ros.supervisor import add_stack_arguments, node_command, run_stack, viewer_commands
from snn_nav.snn import config as config_module
from snn_nav.wire.messages import SESSION_TOPICS, controller_node_name


def first_trial_settings(method, scenario, n_learn, n_test):
    """(start schedule, learning) of the session's first trial: what the stack starts with."""
    for _, count, schedule, learning in session_phases(load_scenario(scenario), method,
                                                       n_learn, n_test):
        if count:
            return schedule, learning
    return 'random', True


def check_session(args):
    """ValueError naming what a session over ROS cannot take: several rooms, or an
    --agent that is not --method's (load_agent) or is the one the controller writes."""
    if len(args.scenario) > 1:
        raise ValueError(f'--scenario {" ".join(args.scenario)}: a session over ROS takes '
                         'one scenario (several rooms: snn-nav run)')
    if args.agent is not None:
        if Path(args.agent).resolve() == (Path(args.out) / 'agent.npz').resolve():
            raise ValueError(f'--agent {args.agent}: is the checkpoint the controller '
                             f'writes into --out {args.out}; give another --out')
        load_agent(args.agent, args.method,
                   config_module.load_overrides(args.config) if args.config else None)


def stack_commands(args):
    """{node name: argv} of the whole stack for one session (check_session first)."""
    out = Path(args.out)
    scenario, = args.scenario
    schedule, learning = first_trial_settings(args.method, scenario, args.learn, args.test)
    scheduling = {'thread_scheduling': args.thread_scheduling}       # every node's
    common = {**scheduling, 'seed': args.seed, 'control_period_s': args.control_period_s}
    config = {'config': str(Path(args.config).resolve())} if args.config else {}
    controller = controller_node_name(args.method)
    controller_params = {**common, **config, 'learning': learning,
                         'checkpoint': str(out / 'agent.npz')}
    if args.method != 'Q':
        controller_params['method'] = args.method
    commands = {
        'sim': node_command('sim', {**common, 'scenario': scenario, 'paused': True,
                                    'start_schedule': schedule, 'auto_reset': False,
                                    'step_limit': args.step_limit}),
        controller: node_command(controller, controller_params),
        'conductor': node_command('conductor', {
            **common, **config, 'method': args.method, 'scenario': scenario,
            'learn': -1 if args.learn is None else args.learn,
            'test': -1 if args.test is None else args.test, 'out': str(out),
            'agent': str(Path(args.agent).resolve()) if args.agent else '',
            'recorder': 'recorder' if args.record else ''}),
    }
    if args.method != 'Q':
        commands['reward'] = node_command('reward', {
            **scheduling, **config, 'method': args.method,
            'added_latency_s': args.reward_latency_s})
    if args.record:
        commands['recorder'] = node_command('recorder', scheduling, ['--output', args.record])
    commands.update(viewer_commands(args))
    return commands


def build_parser():
    parser = argparse.ArgumentParser(
        prog='run_experiment', description='One learning + testing session over ROS 2 '
        '(the same result.json as `snn-nav run`).')
    add_session_arguments(parser, 'runs/ros-latest')
    parser.add_argument('--step-limit', type=int, default=400,
                        help='control steps before a trial times out')
    parser.add_argument('--control-period-s', type=float, default=1.0,
                        help='sim time of one control step (s)')
    parser.add_argument('--reward-latency-s', type=float, default=0.0,
                        help='delay the reward node adds per step (lockstep fault injection)')
    add_stack_arguments(parser)
    return parser


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    try:
        check_session(args)
    except ValueError as error:          # also a ScenarioError or ConfigError
        print(f'run_experiment: {error}', file=sys.stderr)
        return 2

    def prepare():
        """The controller's checkpoint starts as a copy of --agent (the user's file stays
        as it is), or absent: a fresh agent."""
        Path(args.out).mkdir(parents=True, exist_ok=True)
        checkpoint = Path(args.out) / 'agent.npz'
        if args.agent:
            shutil.copyfile(args.agent, checkpoint)
        else:
            checkpoint.unlink(missing_ok=True)
    return run_stack('run_experiment', 'snn_nav.ros.launch', argv, args, stack_commands,
                     controller_node_name(args.method), prepare, SESSION_TOPICS)


if __name__ == '__main__':
    sys.exit(main())

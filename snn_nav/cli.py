"""The `snn-nav` command line: argument parsing only; each subcommand calls the core.

Every handler is named as 'module:function' and imported only when its subcommand
runs, so `snn-nav --help` stays fast and a subcommand pulls in only what it needs.
"""
import argparse
import importlib
import sys

from sim_node.rooms import names as room_names
from snn_nav import __version__
from snn_nav.experiments.methods import METHODS


def _handler(target):
    """Resolve 'module:function' lazily and call it with the parsed arguments."""
    def run(args):
        module, function = target.split(':')
        return getattr(importlib.import_module(module), function)(args)
    return run


def positive_int(text):
    """An argparse type: a whole number >= 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be a positive integer, got {value}')
    return value


def positive_float(text):
    """An argparse type: a finite number > 0."""
    value = float(text)
    if not 0 < value < float('inf'):
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text}')
    return value


def _add_scenario(sub):
    scenario = sub.add_parser('scenario', help='inspect scenarios')
    scenario_sub = scenario.add_subparsers(dest='scenario_command', metavar='ACTION', required=True)
    show = scenario_sub.add_parser('show', help='draw a scenario (and optionally a run) to PNG')
    show.add_argument('scenario', help='scenario number (1), name (scenario1), generated room '
                      '(doorway7, generated7), YAML path, or a group (doorway:0-9) or named '
                      'set (mix), drawn as a grid of its rooms')
    show.add_argument('--out', required=True, help='PNG file to write')
    show.add_argument('--run', help='a result.json whose trajectories to draw over the map')
    show.set_defaults(handler=_handler('snn_nav.experiments.plots:cli_scenario_show'))
    generate = scenario_sub.add_parser(
        'generate', help='write a room of a family, with a way to the target (FAMILYK)',
        description='Write a room of a family (docs/world.md, "Generated rooms"). A knob '
        'takes a number or, where its default is a range, a range A-B drawn per room; '
        'knobs away from their defaults lengthen the room\'s name.')
    generate.add_argument('--family', choices=room_names.FAMILIES, default='open',
                          help='the room family (default: open, the rooms generatedK)')
    generate.add_argument('--seed', type=int, required=True,
                          help='room seed (>= 0); with the defaults, the room FAMILYSEED')
    generate.add_argument('--out', required=True, help='scenario YAML file to write')
    for option, text in room_names.knob_options():
        generate.add_argument(option, metavar='N', help=text)
    generate.set_defaults(handler=_handler('sim_node.rooms.families:cli_generate'))
    world = scenario_sub.add_parser(
        'import', help='a Gazebo world (SDF) as a scenario: what the robot can touch',
        description='Read a Gazebo world or model SDF (includes, model:// URIs, nested models, '
        'poses; boxes, cylinders, spheres, meshes) and write the scenario of what lies within '
        'the robot\'s height band, in px (1 px = 1 cm), checked by the loader '
        '(docs/world.md, "Gazebo worlds").')
    world.add_argument('world', help='a world or model SDF file')
    world.add_argument('--start', action='append', required=True, metavar='X,Y',
                       help='a start circle\'s centre in metres in the world frame (repeat '
                       'for more)')
    world.add_argument('--target', required=True, metavar='X,Y',
                       help='the target\'s centre in metres in the world frame')
    world.add_argument('--out', required=True, help='scenario YAML file to write')
    world.add_argument('--model-path', action='append', metavar='DIR',
                       help='a folder of models for model:// URIs, searched before '
                       'GZ_SIM_RESOURCE_PATH and GAZEBO_MODEL_PATH (repeat for more)')
    world.add_argument('--start-radius-m', type=float, default=0.25,
                       help='start circle radius in metres (default 0.25)')
    world.add_argument('--height-band-m', default='0.02,0.3', metavar='LOW,HIGH',
                       help='the heights above the ground the robot touches, in metres '
                       '(default 0.02,0.3)')
    world.add_argument('--name', help='the scenario\'s name (default: the world file\'s stem)')
    world.set_defaults(handler=_handler('sim_node.gazebo.importer:cli_import'))


def add_session_arguments(parser, out_default):
    """The arguments of one session, the same in `snn-nav run` and the ROS launcher."""
    parser.add_argument('--method', choices=METHODS, required=True)
    parser.add_argument('--scenario', required=True, nargs='+',
                        help='1, 2, 3, a name, a generated room (doorway7, generated7) or a '
                             'YAML path; several, a group (doorway:0-3) or a named set (mix): '
                             'one agent learns in each in turn and is tested in each')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--learn', type=int,
                        help='learning trials per room (default: the paper\'s count)')
    parser.add_argument('--test', type=int,
                        help='testing trials per room (default: the paper\'s count)')
    parser.add_argument('--config', help='YAML overriding the preset\'s open parameters')
    add_agent_argument(parser)
    parser.add_argument('--out', default=out_default, help='output folder (result.json, ...)')


def add_agent_argument(parser, only_tested='--learn 0', aliases=()):
    """--agent FILE.npz, the agent a session starts from, in `snn-nav run` and both ROS
    launchers; `aliases`: older names of the same option (run_robot.py's --checkpoint)."""
    note = ''.join(f' ({alias}: the same option, by its older name)' for alias in aliases)
    parser.add_argument('--agent', *aliases, dest='agent', metavar='FILE.npz',
                        help='start from this agent (an agent.npz of --method\'s config): '
                             f'it learns on; with {only_tested} it is only tested{note}')


def add_sensor_arguments(parser):
    """The world's sensor, the same in `snn-nav run` and `reproduce`."""
    parser.add_argument('--sensor', choices=('rays', 'scan'), default='rays',
                        help='rays: the paper\'s five ultrasonic rays; scan: a full-turn scan of '
                        '--beams beams reduced to the five sectors, as the robot bridge does')
    parser.add_argument('--beams', type=positive_int, default=360, help='beams of the scan')
    parser.add_argument('--sector-width-deg', type=float, default=None,
                        help='scan: each sector\'s width, at most 45 degrees, the default '
                        '(narrower: an ultrasonic cone; the robot bridge\'s parameter of the '
                        'same name)')


def add_motion_arguments(parser):
    """The sim moving as a base does at its rate (sim_node.motion.BaseArc), the same in
    `snn-nav run`, `reproduce` and run_experiment.py; without --base the paper's motion."""
    parser.add_argument('--base', metavar='FILE.yaml',
                        help='move as this base does (config/bases/*.yaml): each step the arc '
                        'of one control period under its limits; default: the paper\'s '
                        'turn-then-drive')
    parser.add_argument('--rate-hz', type=positive_float,
                        help='with --base: control steps per second (default 1)')
    parser.add_argument('--speed-m-s', type=positive_float,
                        help='with --base: forward speed (default 0.15 m/s)')


def _add_run(sub):
    run = sub.add_parser('run', help='one learning + testing session in one process')
    add_session_arguments(run, 'runs/latest')
    run.add_argument('--no-figures', action='store_true',
                     help='write result.json, agent.npz and probe.json only')
    add_sensor_arguments(run)
    add_motion_arguments(run)
    run.set_defaults(handler=_handler('snn_nav.experiments.session:cli_run'))


def _add_probe(sub):
    probe = sub.add_parser('probe', help='a trained agent\'s reflexes: theta for fixed inputs')
    probe.add_argument('agent', help='an agent.npz (snn-nav run, the controller\'s checkpoint)')
    probe.add_argument('--windows', type=int, default=30,
                       help='windows (control steps) per pattern, plasticity off')
    probe.add_argument('--seed', type=int, default=0, help='the probe\'s own Poisson stream')
    probe.add_argument('--json', help='write the probe to this JSON file')
    probe.add_argument('--out', help='write the reflex map to this PNG file')
    probe.set_defaults(handler=_handler('snn_nav.experiments.probe:cli_probe'))


def _add_reproduce(sub):
    rep = sub.add_parser('reproduce', help='the paper\'s comparison over many seeds')
    rep.add_argument('--seeds', type=int, default=10, help='seeds 0..K-1')
    rep.add_argument('--first-seed', type=int, default=0)
    rep.add_argument('--workers', type=int, default=2)
    rep.add_argument('--methods', nargs='+', choices=METHODS, default=list(METHODS))
    rep.add_argument('--scenarios', nargs='+', default=['1', '2', '3'],
                     help='rooms as --scenario names them; a group (doorway:0-19) or a named '
                     'set stands for its rooms, and is summarised as a group too '
                     '(default: 1 2 3)')
    rep.add_argument('--out', default='runs/reproduce')
    rep.add_argument('--quick', action='store_true', help='smoke size, for tests')
    rep.add_argument('--figures', action='store_true', help='per-run figures too')
    rep.add_argument('--ablation', choices=('routing', 'k', 'goal_seeking', 'structured_rooms'),
                     help='run an ablation instead (goal_seeking: S4, S4 with each '
                          'departure of S4x alone, S4x with each undone, S4x; '
                          'structured_rooms: S4r with each of its departures for rooms with '
                          'structure back to the steps before, and all of them)')
    rep.add_argument('--scheduler', help='Dask scheduler address (default: local process pool)')
    add_sensor_arguments(rep)
    add_motion_arguments(rep)
    rep.add_argument('--fresh', action='store_true',
                     help='run every session again, ignoring those kept in OUT/sessions')
    rep.add_argument('--room-per-seed', action='store_true',
                     help='a group\'s i-th room is run (in place, or as a --transfer test) '
                     'by the i-th seed only: doorway:0-19 with --seeds 20 is twenty rooms, '
                     'an agent each')
    rep.add_argument('--transfer', action='store_true',
                     help='the transfer table instead: agents trained in --train-rooms, '
                          'tested with learning off in --test-rooms (--scenarios unused)')
    rep.add_argument('--train-rooms', nargs='+', default=['1,2,3', '1', '2', '3'],
                     metavar='ROOMS', help='--transfer: the train sets, each rooms (or groups, '
                     'named sets) joined by commas (default: 1,2,3 1 2 3)')
    rep.add_argument('--test-rooms', nargs='+', default=['1', '2', '3', '4', 'generated:0-19'],
                     metavar='ROOM', help='--transfer: the test columns, each a room, or a '
                     'group (doorway:0-19, generated:A-B: rooms A..B) or named set in one '
                     'column (default: 1 2 3 4 generated:0-19)')
    rep.add_argument('--learn-on', type=positive_int, default=None, metavar='N',
                     help='--transfer: beside each test column, the same agents after N '
                     'trials of learning in its rooms, then tested there (does learning on '
                     'keep what they knew?)')
    rep.set_defaults(handler=_reproduce)


def _reproduce(args):
    """The comparison or its ablations (reproduce), or the transfer table (transfer)."""
    module = 'transfer:cli_transfer' if args.transfer else 'reproduce:cli_reproduce'
    return _handler(f'snn_nav.experiments.{module}')(args)


def _add_tune(sub):
    tune = sub.add_parser('tune', help='search the open parameters with Optuna')
    tune.add_argument('--method', choices=METHODS, default='S4')
    tune.add_argument('--scenario', default='2')
    tune.add_argument('--trials', type=int, default=20)
    tune.add_argument('--seeds', type=int, default=3, help='tuning seeds per trial')
    tune.add_argument('--first-seed', type=int, default=1000, help='disjoint from reported seeds')
    tune.add_argument('--storage', help='SQLAlchemy URL (default: sqlite file in --out)')
    tune.add_argument('--study', help='study name (default: tune-METHOD-scenarioS)')
    tune.add_argument('--learn', type=int, help='learning trials per session (default: paper)')
    tune.add_argument('--test', type=int, help='testing trials per session (default: paper)')
    tune.add_argument('--workers', type=int, default=1,
                      help='local processes for a trial\'s seeds (without --scheduler)')
    tune.add_argument('--scheduler', help='Dask scheduler address (default: local)')
    tune.add_argument('--out', default='runs/tune')
    tune.set_defaults(handler=_handler('snn_nav.experiments.tune:cli_tune'))


def _add_bench(sub):
    bench = sub.add_parser('bench', help='real-time factor of the SNN engine (and of ROS)')
    bench.add_argument('--seconds', type=float, default=20.0, help='simulated seconds')
    bench.add_argument('--ros', action='store_true',
                       help='ROS-in-the-loop time over in-process time for one S4 session')
    bench.add_argument('--no-brian2', action='store_true', help='skip the Brian2 comparison')
    bench.add_argument('--json', help='write the figures to this JSON file')
    bench.set_defaults(handler=_handler('snn_nav.bench.engine:cli_bench'))


def _add_analyze(sub):
    analyze = sub.add_parser('analyze', help='trials, SR, N_mv and figures from an MCAP bag')
    analyze.add_argument('bag', help='an MCAP bag (recorder_node, run_experiment.py --record)')
    analyze.add_argument('--out', default='runs/analysis',
                         help='folder for summary.json and the figures')
    analyze.add_argument('--movement-threshold-deg', type=float,
                         help='|theta| above which a step is a steering movement (default: '
                              'the one the bag\'s /trial/state records, else the presets\' 1.0)')
    analyze.add_argument('--animate', metavar='FILE', help='also draw the run as a moving '
                         'picture: FILE.gif, or FILE.mp4 where ffmpeg is installed')
    analyze.add_argument('--stride', type=int, default=1,
                         help='--animate: a frame every N steps (and each trial\'s last)')
    analyze.add_argument('--fps', type=float, default=20.0,
                         help='--animate: frames per second of the picture')
    analyze.set_defaults(handler=_handler('snn_nav.bags.analysis:cli_analyze'))


def _add_recover(sub):
    recover = sub.add_parser('recover', help='make a bag cut short (SIGKILL) whole again, '
                             'for every MCAP tool')
    recover.add_argument('bag', metavar='IN', help='an MCAP bag, e.g. one without its summary')
    recover.add_argument('out', metavar='OUT', help='the whole bag to write (overwritten)')
    recover.set_defaults(handler=_handler('snn_nav.bags.recover:cli_recover'))


def _add_topic(sub):
    topic = sub.add_parser('topic', help='the ROS graph\'s topics, as `ros2 topic` shows them')
    verbs = topic.add_subparsers(dest='topic_command', metavar='VERB', required=True)
    handler = _handler('snn_nav.ros.topic:cli_topic')
    listing = verbs.add_parser('list', help='the topics of the graph')
    listing.add_argument('-t', '--show-types', action='store_true', help='with their types')
    info = verbs.add_parser('info', help='a topic\'s type, publishers and subscriptions')
    info.add_argument('-v', '--verbose', action='store_true',
                      help='each endpoint\'s node, type hash, GID and QoS')
    for verb in (listing, info):
        verb.add_argument('--spin-time', type=float, default=3.0,
                          help='seconds to discover the graph before reading it')
    echo = verbs.add_parser('echo', help='a topic\'s messages as YAML')
    echo.add_argument('--once', action='store_true', help='the first message, then exit')
    echo.add_argument('--field', help='only this field, e.g. pose.pose.position')
    echo.add_argument('-f', '--full-length', action='store_true',
                      help='every item of long arrays and strings (default: the first 128)')
    hz = verbs.add_parser('hz', help='a topic\'s rate of messages, once a second')
    hz.add_argument('-w', '--window', type=positive_int, default=10000,
                    help='messages the statistics run over')
    hz.add_argument('--count', type=positive_int, help='exit after this many reports')
    for verb in (info, echo, hz):
        verb.add_argument('topic', help='a topic name, e.g. /ultrasonic')
    for verb in (echo, hz):
        verb.add_argument('--wait-s', type=float, default=5.0,
                          help='seconds to wait for the topic to have a publisher')
    for verb in (listing, info, echo, hz):
        verb.set_defaults(handler=handler)


def _add_replay(sub):
    replay = sub.add_parser('replay', help='republish an MCAP bag onto its topics')
    replay.add_argument('bag', help='an MCAP bag (recorder_node, run_experiment.py --record)')
    replay.add_argument('--rate', type=float, default=1.0,
                        help='speed factor of the recorded timeline (2: twice as fast)')
    replay.add_argument('--topics', nargs='+', help='replay only these topics (default: all)')
    replay.add_argument('--wait-s', type=float, default=2.0,
                        help='wait up to this long for every topic to have a subscriber')
    replay.set_defaults(handler=_handler('snn_nav.ros.nodes.player:cli_replay'))


def _add_view(sub):
    view = sub.add_parser('view', help='serve an MCAP bag to Foxglove, paced as it was recorded')
    view.add_argument('bag', help='an MCAP bag (recorder_node, run_experiment.py --record)')
    view.add_argument('--rate', type=float, default=1.0,
                      help='speed factor of the recorded timeline (2: twice as fast)')
    view.add_argument('--port', type=int, default=8765, help='WebSocket port (0: any free one)')
    view.add_argument('--host', default='127.0.0.1', help='address to bind (the protocol has '
                      'no authentication: anything but 127.0.0.1 is warned of)')
    view.add_argument('--loop', action='store_true', help='play again and again (Ctrl-C ends)')
    view.set_defaults(handler=_handler('snn_nav.foxglove.bag_view:cli_view'))


def build_parser():
    parser = argparse.ArgumentParser(
        prog='snn-nav',
        description='Spiking neural network collision avoidance with reward-modulated STDP.')
    parser.add_argument('--version', action='version', version=f'snn-nav {__version__}')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    for add in (_add_scenario, _add_run, _add_probe, _add_reproduce, _add_tune, _add_bench,
                _add_analyze, _add_recover, _add_replay, _add_topic, _add_view):
        add(sub)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return args.handler(args) or 0
    except KeyboardInterrupt:          # Ctrl-C, even while a handler's imports still load
        return 130


if __name__ == '__main__':
    sys.exit(main())

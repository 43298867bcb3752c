"""`snn-nav topic`: ros2cli's formats, and the verbs beside a running stack in its namespace."""
import math
import os
import re
import signal
import subprocess
import sys

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from ros_probe import Probe
from snn_nav.cli import main as snn_nav
from snn_nav.ros.message_text import field_of, field_path, to_yaml
from snn_nav.ros.topic import RateMeter


def test_a_scan_prints_as_ros2_topic_echo_prints_it():
    scan = LaserScan(angle_min=-math.pi / 2, range_max=3.0, ranges=[0.5, math.inf, 1.25])
    scan.header.frame_id = 'base_link'
    received = deserialize_message(serialize_message(scan), LaserScan)   # float32s now
    assert to_yaml(received) == '\n'.join([
        'header:', '  stamp:', '    sec: 0', '    nanosec: 0', '  frame_id: base_link',
        'angle_min: -1.5707963705062866',               # a float32, widened
        'angle_max: 0.0', 'angle_increment: 0.0', 'time_increment: 0.0', 'scan_time: 0.0',
        'range_min: 0.0', 'range_max: 3.0', 'ranges:', '- 0.5', '- .inf', '- 1.25',
        'intensities: []', ''])


def test_bytes_long_arrays_and_single_fields_print_as_ros2cli_prints_them():
    array = DiagnosticArray(status=[DiagnosticStatus(level=DiagnosticStatus.ERROR,
                                                     message='collision')])
    assert '- level: "\\x02"\n  name: \'\'\n  message: collision\n' in to_yaml(array)
    odom = Odometry()
    odom.pose.pose.position.x = 1.5
    assert to_yaml(field_of(odom, field_path(Odometry, 'pose.pose.position'))) == \
        'x: 1.5\ny: 0.0\nz: 0.0\n'
    assert to_yaml(field_of(odom, field_path(Odometry, 'child_frame_id'))) == "''\n"
    assert to_yaml(odom.pose.covariance, truncate=4) == '- 0.0\n' * 4 + "- '...'\n"
    assert yaml.safe_load(to_yaml(odom))['pose']['covariance'] == [0.0] * 36


def test_a_field_the_message_lacks_is_named():
    with pytest.raises(ValueError, match="--field pose.x: pose has no field 'x'"):
        field_path(Odometry, 'pose.x')
    with pytest.raises(ValueError, match="--field header.stamp.sec.more: header.stamp.sec "
                                         "has no field 'more'"):
        field_path(Odometry, 'header.stamp.sec.more')


def test_hz_reports_the_intervals_of_its_window_as_ros2cli():
    meter = RateMeter(window=2)
    assert meter.report() is None                       # nothing yet
    for arrival_s in (0.0, 0.1, 0.3):
        meter.add(round(arrival_s * 1e9))
    assert meter.report() == ('average rate: 6.667\n\tmin: 0.100s max: 0.200s '
                              'std dev: 0.05000s window: 2')
    assert meter.report() is None                       # no new message since
    meter.add(round(1.3e9))                             # the window drops the oldest
    assert meter.report().endswith('max: 1.000s std dev: 0.40000s window: 2')


@pytest.mark.parametrize('argv, problem', [
    (['echo', '/a b'], "topic name '/a b' is invalid: topic name must not contain characters "
                       "other than alphanumerics, '_', '~', '{', or '}'"),
    (['hz', 'a//b'], "topic name 'a//b' is invalid: topic name must not contain repeated '/'"),
    (['echo', '/ultrasonic', '--wait-s', '0.2'],
     'topic /ultrasonic has no publisher (waited 0.2 s; is the stack up, in this namespace '
     'and ROS_DOMAIN_ID?)'),
    (['info', '/ultrasonic', '--spin-time', '0.1'],
     "unknown topic '/ultrasonic' (no node publishes or subscribes it)"),
])
def test_what_cannot_be_done_is_one_line_and_exit_2(ros_domain, capsys, argv, problem):
    assert snn_nav(['topic', *argv]) == 2
    assert capsys.readouterr().err == f'snn-nav topic {argv[0]}: {problem}\n'


def test_a_type_without_a_python_class_here_is_one_line(ros_domain, spawn, tmp_path):
    """A publisher of a type this process cannot load (visualization_msgs hidden from the
    command behind an empty package of that name): one line, exit 2."""
    hidden = tmp_path / 'visualization_msgs'
    hidden.mkdir()
    (hidden / '__init__.py').write_text('')
    (hidden / 'msg.py').write_text('')
    with Probe(ros_domain) as probe:
        probe.node.create_publisher(MarkerArray, '/markers', 1)
        echo = spawn([sys.executable, '-m', 'snn_nav.cli', 'topic', 'echo', '/markers'],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                     env=dict(os.environ, PYTHONPATH=str(tmp_path)))
        _, err = echo.communicate(timeout=60)
    assert echo.returncode == 2
    assert err == ('snn-nav topic echo: topic /markers: message type '
                   'visualization_msgs/msg/MarkerArray: no Python class '
                   'visualization_msgs.msg.MarkerArray installed\n')


# Beside a running stack, in its namespace (--namespace lab: every topic under /lab): the
# launcher runs the verbs in its network namespace and environment, each output after a
# '== NAME' line.
VERBS = {
    'state': 'snn-nav topic echo /lab/trial/state --once',  # the loop is live: all nodes up
    'list': 'snn-nav topic list -t --spin-time 6',   # a loaded machine discovers slowly
    'info': 'snn-nav topic info -v /lab/trial/state',
    'scan': 'snn-nav topic echo /lab/ultrasonic --once',
    'position': 'snn-nav topic echo /lab/odom --once --field pose.pose.position',
    'hz': 'snn-nav topic hz /lab/odom --count 2',
}
BESIDE = ' && '.join(f'echo "== {name}" && {command}' for name, command in VERBS.items())
LISTED = ['/lab/clock [rosgraph_msgs/msg/Clock]', '/lab/cmd_vel [geometry_msgs/msg/Twist]',
          '/lab/odom [nav_msgs/msg/Odometry]',
          '/lab/robot/markers [visualization_msgs/msg/MarkerArray]',
          '/lab/scenario/map [std_msgs/msg/String]',
          '/lab/scenario/markers [visualization_msgs/msg/MarkerArray]',
          '/lab/target/angle [geometry_msgs/msg/Vector3Stamped]',
          '/lab/target/distance [sensor_msgs/msg/Range]',
          '/lab/trial/outcome [diagnostic_msgs/msg/DiagnosticArray]',
          '/lab/trial/path [nav_msgs/msg/Path]', '/lab/trial/state [std_msgs/msg/String]',
          '/lab/ultrasonic [sensor_msgs/msg/LaserScan]']


def test_the_verbs_beside_a_running_stack_print_what_it_publishes(ros_domain, spawn, tmp_path):
    process = spawn([sys.executable, '-m', 'snn_nav.ros.launch', '--method', 'Q', '--scenario',
                     '1', '--seed', '2', '--learn', '100000', '--test', '0', '--out',
                     str(tmp_path), '--namespace', 'lab', '--no-graph-check', '--beside', BESIDE],
                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = []
    for line in process.stderr:
        log.append(line)
        if 'beside command' in line and 'exited with code' in line:
            break
    process.send_signal(signal.SIGINT)
    out, rest = process.communicate(timeout=60)
    log = ''.join(log) + rest
    assert f'beside command {BESIDE!r} exited with code 0' in log, log
    assert process.returncode == 130 and 'Traceback' not in log + out, log
    printed = dict(part.split('\n', 1) for part in out.split('== ')[1:])
    assert list(printed) == list(VERBS), out
    state, = yaml.safe_load_all(printed['state'].removesuffix('---\n'))
    assert yaml.safe_load(state['data'])['phase'] == 'learning'
    listing = printed['list'].splitlines()
    assert [line for line in LISTED if line not in listing] == [], printed['list']
    assert re.match(r'Type: std_msgs/msg/String\n\nPublisher count: 1\n\n'
                    r'Node name: conductor\nNode namespace: /lab\n', printed['info']), \
        printed['info']
    assert '  Durability: TRANSIENT_LOCAL\n' in printed['info']
    assert printed['scan'].endswith('---\n')
    scan, = yaml.safe_load_all(printed['scan'].removesuffix('---\n'))
    assert scan['header']['frame_id'] == 'base_link' and len(scan['ranges']) == 5
    assert '\nranges:\n- ' in printed['scan']                # one value a line
    position, = yaml.safe_load_all(printed['position'].removesuffix('---\n'))
    assert set(position) == {'x', 'y', 'z'} and 0 < position['x'] < 8
    reports = re.findall(r'^average rate: (\d+\.\d{3})\n\tmin: \d+\.\d{3}s max: \d+\.\d{3}s '
                         r'std dev: \d+\.\d{5}s window: (\d+)$', printed['hz'], re.MULTILINE)
    assert len(reports) == 2 and all(float(rate) > 0 and int(window) > 0
                                     for rate, window in reports), printed['hz']


def test_ctrl_c_ends_an_echo_quietly(ros_domain, spawn):
    """Stopped while it prints a stream: exit 130 (a shell's 'stopped by Ctrl-C'), no
    traceback, and every message it printed whole."""
    with Probe(ros_domain) as probe:
        chatter = probe.node.create_publisher(String, '/chatter', 10)
        echo = spawn([sys.executable, '-m', 'snn_nav.cli', 'topic', 'echo', '/chatter'],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        os.set_blocking(echo.stdout.fileno(), False)
        printed = []

        def two_echoed():
            chatter.publish(String(data='hello'))
            try:
                printed.append(os.read(echo.stdout.fileno(), 1 << 16))
            except BlockingIOError:
                pass                    # nothing printed since
            return b''.join(printed).count(b'---') >= 2

        probe.spin_until(two_echoed, 60, 'two messages echoed')
        echo.send_signal(signal.SIGINT)
        os.set_blocking(echo.stdout.fileno(), True)
        out, err = echo.communicate(timeout=30)
    assert echo.returncode == 130 and err == b''
    assert set((b''.join(printed) + out).split(b'---\n')[:-1]) == {b'data: hello\n'}

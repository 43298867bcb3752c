"""DDS processes run where only loopback exists."""
import subprocess

from snn_nav.isolation import isolated_command, isolated_env


def test_isolated_command_sees_only_loopback():
    argv = isolated_command(['ip', '-o', 'link', 'show'], require=True)
    links = subprocess.run(argv, env=isolated_env(), capture_output=True, text=True,
                           check=True).stdout.splitlines()
    names = [line.split(':')[1].strip() for line in links]
    assert names == ['lo']
    assert 'state UNKNOWN' in links[0] or 'UP' in links[0]


def test_isolated_env_sets_localhost_discovery():
    env = isolated_env({'PATH': '/usr/bin'})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['PATH'] == '/usr/bin'

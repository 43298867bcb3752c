"""The package builds with colcon as an ament_python package and its nodes run from there."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COLCON = Path(sys.executable).parent / 'colcon'


@pytest.mark.skipif(not COLCON.exists(), reason='colcon is not installed in this venv')
def test_colcon_build_installs_runnable_nodes(tmp_path):
    env = {**os.environ, 'PATH': f'{COLCON.parent}{os.pathsep}{os.environ["PATH"]}'}
    build = subprocess.run(
        [str(COLCON), '--log-base', 'log', 'build', '--base-paths', str(ROOT),
         '--build-base', 'build', '--install-base', 'install',
         '--event-handlers', 'console_direct-'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    install = tmp_path / 'install' / 'snn_nav'
    site = next((install / 'lib').glob('python3*/site-packages'))
    for node in ('sim_node', 'snn_controller_node', 'reward_node', 'qlearning_node',
                 'conductor_node', 'recorder_node', 'viewer_node',
                 'robot_bridge_node'):
        assert (install / 'lib' / 'snn_nav' / node).exists(), node
    assert (install / 'share' / 'snn_nav' / 'config' / 'sim_node.yaml').exists()
    assert (install / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'snn_nav').exists()
    run = subprocess.run([str(install / 'lib' / 'snn_nav' / 'sim_node'), '--help'],
                         env={**env, 'PYTHONPATH': str(site)}, capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert 'usage: sim_node' in run.stdout and 'control_period_s' in run.stdout

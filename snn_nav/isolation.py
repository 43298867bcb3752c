"""Run a command in a loopback-only network namespace, so DDS traffic never leaves the host.

Fast DDS binds and multicasts on every interface even with
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so tests and the demo run their DDS
processes inside a fresh network namespace that has only `lo`:
- as root: `unshare -n`;
- elsewhere, where user namespaces are allowed: `unshare -rn`;
- else the command runs as it is, with LOCALHOST discovery, and a warning says so.

Usage: python -m snn_nav.isolation [--require] -- COMMAND [ARG ...]
"""
import functools
import os
import shlex
import shutil
import subprocess
import sys

INSIDE_MARK = 'SNN_NAV_ISOLATED'


@functools.cache
def _unshare_flags():
    """The unshare flags that work here, or None where no namespace can be made (probed
    once a process: what the machine allows does not change while it runs)."""
    if shutil.which('unshare') is None or shutil.which('ip') is None:
        return None
    candidates = (['-n'], ['-rn']) if os.geteuid() == 0 else (['-rn'],)
    for flags in candidates:
        probe = subprocess.run(['unshare', *flags, 'true'], capture_output=True)
        if probe.returncode == 0:
            return flags
    return None


def isolated_command(command, require=False):
    """The argv that runs `command` (a list) in a loopback-only namespace.

    Returns the command unchanged when already inside one. With `require`, raises
    RuntimeError where no namespace can be made instead of falling back.
    """
    if os.environ.get(INSIDE_MARK) == '1':
        return list(command)
    flags = _unshare_flags()
    if flags is None:
        if require:
            raise RuntimeError('cannot create a network namespace here (need root or '
                               'user namespaces, and the `unshare` and `ip` tools)')
        print('snn_nav.isolation: no network namespace available; running with '
              'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST only', file=sys.stderr)
        return list(command)
    script = f'ip link set lo up && exec {shlex.join(command)}'
    return ['unshare', *flags, 'bash', '-c', script]


def isolated_env(env=None):
    """The environment for processes inside the namespace: localhost discovery only."""
    env = dict(os.environ if env is None else env)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env[INSIDE_MARK] = '1'
    return env


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    require = '--require' in argv[:argv.index('--')] if '--' in argv else False
    if '--' not in argv or argv.index('--') == len(argv) - 1:
        print(__doc__, file=sys.stderr)
        return 2
    command = argv[argv.index('--') + 1:]
    try:
        argv_inside = isolated_command(command, require=require)
    except RuntimeError as error:
        print(f'snn_nav.isolation: {error}', file=sys.stderr)
        return 2
    return subprocess.call(argv_inside, env=isolated_env())


if __name__ == '__main__':
    sys.exit(main())

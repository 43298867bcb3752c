"""The `ros2msg` definition text of a message type, as rosbag2 stores it in an MCAP schema.

An MCAP bag is self-describing only if each schema carries the type's `.msg` text and
the text of every type it depends on, so that a reader without our ROS installation
(Foxglove, `rosbags`, `mcap_ros2`) can decode it. rosbag2 writes the top-level text
followed by one block per dependency:

    ================================================================================
    MSG: std_msgs/Header
    <text of Header.msg>

The `.msg` files are read from `<prefix>/share/<package>/msg/`, where `<prefix>` is
an `AMENT_PREFIX_PATH` entry (a sourced ROS install) or the prefix that holds the
package's generated Python module (the PyPI wheels in a venv, or /opt/ros/jazzy).
"""
import importlib.util
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

SEPARATOR = '=' * 80

# ROS 2 .msg primitive types (rosidl), and the bounded-string forms of the text types.
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
})
_BOUNDED_TEXT = re.compile(r'^w?string<=\d+$')
_ARRAY_SUFFIX = re.compile(r'\[[^\]]*\]$')


class SchemaError(LookupError):
    """A message type whose definition cannot be found or read."""


def split_type_name(type_name):
    """('pkg', 'Type') from 'pkg/msg/Type' or 'pkg/Type'; ValueError on anything else."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        parts = [parts[0], parts[2]]
    if len(parts) != 2 or not all(parts):
        raise ValueError(f'message type {type_name!r}: expected "pkg/msg/Type" or "pkg/Type"')
    return parts[0], parts[1]


def message_class(type_name):
    """The generated Python class of 'pkg/msg/Type' (what rclpy publishes and subscribes)."""
    package, name = split_type_name(type_name)
    try:
        return getattr(importlib.import_module(f'{package}.msg'), name)
    except (ImportError, AttributeError):
        raise SchemaError(f'message type {package}/msg/{name}: no Python class '
                          f'{package}.msg.{name} installed') from None


def _module_prefix(package):
    """The install prefix above the package's Python module, or None (not installed)."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return None
    if spec is None or spec.origin is None:
        return None
    for parent in Path(spec.origin).resolve().parents:
        if (parent / 'share' / package).is_dir():
            return parent
    return None


def search_prefixes(package):
    """The prefixes searched for `share/<package>/msg`, in order, without duplicates."""
    candidates = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    candidates += [_module_prefix(package), Path(sys.prefix)]
    prefixes = []
    for prefix in candidates:
        if prefix is not None and prefix not in prefixes:
            prefixes.append(prefix)
    return prefixes


@lru_cache(maxsize=None)
def msg_text(package, name):
    """The text of `<package>/msg/<name>.msg` from the first prefix that has it."""
    prefixes = search_prefixes(package)
    for prefix in prefixes:
        path = prefix / 'share' / package / 'msg' / f'{name}.msg'
        if path.is_file():
            return path.read_text(encoding='utf-8')
    searched = ', '.join(str(p / 'share' / package / 'msg') for p in prefixes)
    raise SchemaError(f'message type {package}/msg/{name}: no {name}.msg in {searched}')


def field_types(text, package):
    """The non-primitive types ('pkg', 'Type') the fields of a .msg text refer to, in order.

    Constants ('int8 FOO=1') are primitive by rule; a type without a package ('Header'
    inside std_msgs) belongs to `package`, as rosidl resolves it.
    """
    found = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = _ARRAY_SUFFIX.sub('', line.split()[0])
        if field_type in PRIMITIVE_TYPES or _BOUNDED_TEXT.match(field_type):
            continue
        dependency = split_type_name(field_type) if '/' in field_type else (package, field_type)
        if dependency not in found:
            found.append(dependency)
    return found


@lru_cache(maxsize=None)
def ros2msg_definition(type_name):
    """The full definition text of `type_name` ('pkg/msg/Type'), dependencies included.

    Dependencies appear once each, depth first in field order, as rosbag2 writes them.
    """
    package, name = split_type_name(type_name)
    blocks = [msg_text(package, name)]
    seen = {(package, name)}
    pending = list(reversed(field_types(blocks[0], package)))
    while pending:
        dependency = pending.pop()
        if dependency in seen:
            continue
        seen.add(dependency)
        text = msg_text(*dependency)
        blocks.append(f'{SEPARATOR}\nMSG: {dependency[0]}/{dependency[1]}\n{text}')
        pending.extend(reversed(field_types(text, dependency[0])))
    return '\n'.join(block.rstrip('\n') for block in blocks) + '\n'

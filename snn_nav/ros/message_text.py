"""A message as `ros2 topic echo` prints it: YAML, fields in their declaration order.

Nested messages are mappings, sequences and fixed arrays lists (`ranges:` one value a
line), `byte` fields the characters of their bytes (`level: "\\0"`), floats as Python
prints them (a float32 widened: `0.15000000596046448`), infinities `.inf`. Sequences and
strings longer than `truncate` keep their first `truncate` items, then '...', as
ros2cli's default (128) does. Built from the generated classes' own field tables, so
every installed message type prints without further code.
"""
import array
import sys

import numpy as np
import yaml

TRUNCATE = 128


def is_message(value):
    return hasattr(type(value), 'get_fields_and_field_types')


def plain(value, truncate=TRUNCATE):
    """`value` (a message, or one of its fields) as dicts, lists and scalars."""
    if is_message(value):
        return {name: plain(getattr(value, name), truncate)
                for name in value.get_fields_and_field_types()}
    if isinstance(value, bytes):
        value = ''.join(map(chr, value))
    if isinstance(value, str):
        return value if truncate is None or len(value) <= truncate \
            else value[:truncate] + '...'
    if isinstance(value, (list, tuple, array.array, np.ndarray)):
        items = [plain(item, truncate) for item in value[:truncate]]
        return items + ['...'] if truncate is not None and len(value) > truncate else items
    if isinstance(value, np.generic):
        return value.item()
    return value


def to_yaml(value, truncate=TRUNCATE):
    """The YAML text of a message or field value (a scalar as its YAML scalar alone)."""
    text = yaml.safe_dump(plain(value, truncate), sort_keys=False, allow_unicode=True,
                          default_flow_style=False, width=sys.maxsize)
    return text.removesuffix('...\n')       # the end-of-document mark after a scalar


def field_path(message_class, field):
    """The names of a dotted field ('pose.pose.position') of `message_class`, checked
    against its fields; a ValueError names the first that it lacks."""
    names = [name for name in field.split('.') if name]
    value = message_class()
    for depth, name in enumerate(names):
        if not (is_message(value) and name in value.get_fields_and_field_types()):
            within = '.'.join(names[:depth]) or 'the message'
            raise ValueError(f'--field {field}: {within} has no field {name!r}')
        value = getattr(value, name)
    if not names:
        raise ValueError(f'--field {field!r}: no field named')
    return names


def field_of(message, names):
    """The value at a field_path of `message`."""
    for name in names:
        message = getattr(message, name)
    return message

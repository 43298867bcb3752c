"""Hypothesis strategies of what a stranger can publish on a topic: any bytes, any
well-formed message of the topic's type (any field values: NaN, inf, stamps from long
ago and far ahead, labels and lengths of any kind), and real messages damaged
(truncated, bytes changed, another encapsulation header: big endian or a kind that
is not plain CDR). Everything is derived from the message class, so a new topic needs
no new strategy."""
import importlib
import math

from hypothesis import strategies as st
from rclpy.serialization import serialize_message
from rosidl_parser import definition

MAX_ELEMENTS = 6           # sequences: a few elements is enough to get lengths wrong
_INTEGER_BITS = {'int8': 8, 'int16': 16, 'int32': 32, 'int64': 64}
FAR_AHEAD_S = 2 ** 31 - 1
# Encapsulation headers: big endian plain CDR, parameter lists, XCDR2, and nonsense.
HEADERS = (b'\x00\x00\x00\x00', b'\x00\x02\x00\x00', b'\x00\x03\x00\x00',
           b'\x00\x07\x00\x00', b'\x00\x0b\x00\x00', b'\xff\xff\xff\xff')


def _floats(bits):
    return st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0]),
                     st.floats(width=bits, allow_nan=True, allow_infinity=True))


def _basic(typename):
    if typename in ('float', 'double', 'long double'):
        return _floats(32 if typename == 'float' else 64)
    if typename == 'boolean':
        return st.booleans()
    if typename in ('octet', 'char', 'uint8'):
        return st.integers(0, 255).map(lambda value: bytes([value])) if typename == 'octet' \
            else st.integers(0, 255)
    if typename.startswith('uint'):
        return st.integers(0, 2 ** int(typename[4:]) - 1)
    bits = _INTEGER_BITS[typename]
    return st.integers(-2 ** (bits - 1), 2 ** (bits - 1) - 1)


def _value(slot_type):
    if isinstance(slot_type, definition.BasicType):
        return _basic(slot_type.typename)
    if isinstance(slot_type, definition.AbstractString):
        return st.text(max_size=12)
    if isinstance(slot_type, definition.NamespacedType):
        module = importlib.import_module('.'.join(slot_type.namespaces))
        return any_message(getattr(module, slot_type.name))
    if isinstance(slot_type, definition.Array):
        return st.lists(_value(slot_type.value_type), min_size=slot_type.size,
                        max_size=slot_type.size)
    if isinstance(slot_type, definition.AbstractSequence):
        size = getattr(slot_type, 'maximum_size', MAX_ELEMENTS)
        return st.lists(_value(slot_type.value_type), max_size=min(size, MAX_ELEMENTS))
    raise TypeError(f'no strategy for {slot_type!r}')


def any_message(message_class):
    """Messages of `message_class` with any value in every field."""
    if message_class.__name__ == 'Time':          # builtin_interfaces: a stamp
        return st.builds(message_class, sec=st.one_of(
            st.sampled_from([0, -1, FAR_AHEAD_S, -2 ** 31]), st.integers(-2 ** 31, 2 ** 31 - 1)),
            nanosec=st.integers(0, 10 ** 9 - 1))
    fields = {slot[1:]: _value(slot_type) for slot, slot_type in
              zip(message_class.__slots__, message_class.SLOT_TYPES)}
    return st.builds(message_class, **fields)


def damaged(data):
    """`data` cut short, with bytes changed, or under another encapsulation header."""
    cut = st.integers(0, len(data) - 1).map(lambda length: data[:length])
    changed = st.lists(st.tuples(st.integers(0, len(data) - 1), st.integers(0, 255)),
                       min_size=1, max_size=4).map(lambda edits: _edit(data, edits))
    foreign = st.sampled_from(HEADERS).map(lambda header: header + data[4:])
    longer = st.binary(min_size=1, max_size=16).map(lambda tail: data + tail)
    return st.one_of(cut, changed, foreign, longer)


def _edit(data, edits):
    edited = bytearray(data)
    for offset, value in edits:
        edited[offset] = value
    return bytes(edited)


def garbage(message_class, examples=()):
    """Everything a stranger may publish on a topic of `message_class`: random bytes,
    well-formed messages of any content (serialized), and `examples` (real serialized
    messages) or well-formed ones damaged."""
    well_formed = any_message(message_class).map(serialize_message)
    originals = st.sampled_from(examples) if examples else well_formed
    return st.one_of(st.binary(max_size=64), well_formed, originals.flatmap(damaged))

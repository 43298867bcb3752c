"""Reading and writing serialized ROS 2 messages (CDR) field by field, without rclpy.

What DDS delivers to a raw subscription, and what a bag stores, is one message in
classic CDR (XCDR1, as rmw_fastrtps and rmw_cyclonedds write it): a 4-byte
encapsulation header (0x0001 little endian, 0x0000 big endian, then two option
bytes) and the fields in declaration order, each aligned to its own size (4 for
float32 / uint32 / a string's or sequence's length, 8 for float64) counted from the
start of the payload, after the header. A string is its uint32 length (with the
NUL), its bytes and the NUL; a sequence is its uint32 count and the elements.

Reading a few fields this way costs microseconds, where rclpy's conversion into a
Python message object costs tens (an Odometry over 100 us); writing a message is the
same, and rclpy publishes the bytes as they are (`Publisher.publish(bytes)`). Every
problem in reading (a foreign encapsulation, a truncated buffer, a string without
its NUL) is a ValueError that names the message being read and the field. Writing
is little endian, as rmw_fastrtps writes on every machine ROS 2 runs on.
"""
import struct

import numpy as np

HEADER_BYTES = 4
_LITTLE_ENDIAN_HEADER = b'\x00\x01\x00\x00'
_NS_PER_S = 1_000_000_000


class _Layouts:
    """The compiled layouts of one byte order: what a reader unpacks with, made once
    (a format string parsed per field would cost as much as the field's reading)."""

    def __init__(self, order):
        self.order = order
        self.uint8, self.int32, self.uint32, self.time = (struct.Struct(order + kind)
                                                          for kind in ('B', 'i', 'I', 'iI'))
        self.float32 = np.dtype(np.float32).newbyteorder(order)
        self.float64 = np.dtype(np.float64).newbyteorder(order)
        self._runs = {}

    def run(self, kind, count):
        """The Struct of `count` consecutive fields of struct `kind` ('f' or 'd')."""
        layout = self._runs.get((kind, count))
        if layout is None:
            layout = self._runs[kind, count] = struct.Struct(f'{self.order}{count}{kind}')
        return layout


_BYTE_ORDERS = {b'\x00\x01': _Layouts('<'), b'\x00\x00': _Layouts('>')}
_LITTLE_ENDIAN = _BYTE_ORDERS[_LITTLE_ENDIAN_HEADER[:2]]     # what CdrWriter writes


class CdrReader:
    """A cursor over one serialized message; each read takes the next field(s).

    what: the message being read, e.g. 'sensor_msgs/LaserScan on /ultrasonic', for
    errors; `field` arguments name what is read, for errors too. Readers that need a
    field deep inside skip the ones before it.
    """
    __slots__ = ('data', 'what', 'offset', '_size', '_layouts')

    def __init__(self, data, what):
        self.data, self.what = data, what
        self._size = len(data)
        if self._size < HEADER_BYTES:
            raise ValueError(f'{what}: {self._size} bytes, too short for a CDR header')
        self._layouts = _BYTE_ORDERS.get(bytes(data[:2]))
        if self._layouts is None:
            raise ValueError(f'{what}: encapsulation 0x{bytes(data[:2]).hex()} is not plain '
                             'CDR (0x0001 little endian or 0x0000 big endian)')
        self.offset = HEADER_BYTES

    def _take(self, size, alignment, field):
        """The offset of the next `size` bytes aligned to `alignment`; moves past them."""
        offset = self.offset
        start = offset + (HEADER_BYTES - offset) % alignment
        end = start + size
        if end > self._size:
            raise ValueError(f'{self.what}: truncated: {field} needs bytes {start}..{end}, '
                             f'the message has {self._size}')
        self.offset = end
        return start

    def uint8(self, field):
        return self._layouts.uint8.unpack_from(self.data, self._take(1, 1, field))[0]

    def uint32(self, field):
        return self._layouts.uint32.unpack_from(self.data, self._take(4, 4, field))[0]

    def float32s(self, count, field):
        """`count` consecutive float32 fields, as Python floats (exactly the float32s)."""
        return self._layouts.run('f', count).unpack_from(self.data,
                                                         self._take(4 * count, 4, field))

    def float64s(self, count, field):
        """`count` consecutive float64 fields (a Point, a Quaternion, a fixed array)."""
        return self._layouts.run('d', count).unpack_from(self.data,
                                                         self._take(8 * count, 8, field))

    def skip(self, count, size, field):
        """Pass over `count` fields of `size` bytes (aligned to it) that are not needed."""
        self._take(count * size, size, field)

    def time_ns(self, field='stamp'):
        """A builtin_interfaces/Time (int32 sec, uint32 nanosec) in nanoseconds."""
        sec, nanosec = self._layouts.time.unpack_from(self.data, self._take(8, 4, field))
        if nanosec >= _NS_PER_S:
            raise ValueError(f'{self.what}: {field}.nanosec is {nanosec}, not below 10^9')
        return sec * _NS_PER_S + nanosec

    def string(self, field):
        """A string: its length counts the NUL, which must be there."""
        length = self.uint32(field)
        if length == 0:
            return ''
        start = self._take(length, 1, field)
        end = start + length - 1
        if self.data[end] != 0:
            raise ValueError(f'{self.what}: {field} is not NUL-terminated')
        try:
            return str(self.data[start:end], 'utf-8')
        except UnicodeDecodeError as error:
            raise ValueError(f'{self.what}: {field} is not UTF-8 ({error.reason})') from None

    def header(self):
        """A std_msgs/Header: (stamp_ns, frame_id)."""
        return self.time_ns('header.stamp'), self.string('header.frame_id')

    def count(self, field):
        """The element count of a sequence."""
        return self.uint32(field)

    def skip_sequence(self, size, field):
        """Pass over a sequence of `size`-byte elements."""
        count = self.count(field)
        self._take(count * size, size if count else 1, field)

    def _array(self, dtype, field):
        count = self.count(field)
        size = dtype.itemsize
        start = self._take(size * count, size if count else 1, field)
        return np.frombuffer(self.data, dtype, count, start).astype(dtype.type)

    def float32_sequence(self, field):
        """A float32[] as a native float32 array (a copy: the buffer may be reused)."""
        return self._array(self._layouts.float32, field)

    def float64_sequence(self, field):
        return self._array(self._layouts.float64, field)


class CdrWriter:
    """Builds one little-endian message; each call appends the next field(s), aligned."""
    __slots__ = ('buffer',)

    def __init__(self):
        self.buffer = bytearray(_LITTLE_ENDIAN_HEADER)

    def _align(self, alignment):
        padding = (HEADER_BYTES - len(self.buffer)) % alignment
        if padding:
            self.buffer += bytes(padding)

    def uint8(self, value):
        self.buffer.append(value)
        return self

    def int32(self, value):
        self._align(4)
        self.buffer += _LITTLE_ENDIAN.int32.pack(value)
        return self

    def uint32(self, value):
        self._align(4)
        self.buffer += _LITTLE_ENDIAN.uint32.pack(value)
        return self

    def time(self, stamp_ns):
        """A builtin_interfaces/Time (int32 sec, uint32 nanosec) of a stamp in ns."""
        self._align(4)
        self.buffer += _LITTLE_ENDIAN.time.pack(*divmod(int(stamp_ns), _NS_PER_S))
        return self

    def string(self, text):
        encoded = text.encode('utf-8')
        self.uint32(len(encoded) + 1)
        self.buffer += encoded + b'\x00'
        return self

    def header(self, stamp_ns, frame_id):
        """A std_msgs/Header."""
        return self.time(stamp_ns).string(frame_id)

    def float32s(self, *values):
        self._align(4)
        self.buffer += _LITTLE_ENDIAN.run('f', len(values)).pack(*values)
        return self

    def float64s(self, *values):
        self._align(8)
        self.buffer += _LITTLE_ENDIAN.run('d', len(values)).pack(*values)
        return self

    def zeros(self, count, size):
        """`count` fields of `size` bytes left at zero (a covariance nobody estimates)."""
        self._align(size)
        self.buffer += bytes(count * size)
        return self

    def _array(self, values, dtype):
        if len(values) == 0:
            return self.uint32(0)
        values = np.ascontiguousarray(values, dtype=dtype)
        self.uint32(values.size)
        self._align(dtype.itemsize)
        self.buffer += values.tobytes()
        return self

    def float32_sequence(self, values):
        return self._array(values, _LITTLE_ENDIAN.float32)

    def float64_sequence(self, values):
        return self._array(values, _LITTLE_ENDIAN.float64)

    def mark(self, alignment):
        """Where the next field of `alignment` bytes starts (aligning for it), for the
        `rewrite_*` functions."""
        self._align(alignment)
        return len(self.buffer)

    def bytes(self):
        return bytes(self.buffer)


# Rewriting fields in place, at the offsets CdrWriter.mark gave while the message was
# written: a message of fixed layout is then built once and only its changing fields
# are written per use.
def rewrite_time(buffer, offset, stamp_ns):
    _LITTLE_ENDIAN.time.pack_into(buffer, offset, *divmod(int(stamp_ns), _NS_PER_S))


def rewrite_uint32(buffer, offset, value):
    _LITTLE_ENDIAN.uint32.pack_into(buffer, offset, value)


def rewrite_float32s(buffer, offset, *values):
    _LITTLE_ENDIAN.run('f', len(values)).pack_into(buffer, offset, *values)


def rewrite_float64s(buffer, offset, *values):
    _LITTLE_ENDIAN.run('d', len(values)).pack_into(buffer, offset, *values)


def leading_stamp_ns(data, what='CDR message'):
    """The stamp a message begins with (a Header's, or a builtin Time), in nanoseconds."""
    return CdrReader(data, what).time_ns()

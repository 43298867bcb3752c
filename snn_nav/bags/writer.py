"""A rosbag2-compatible MCAP writer: what `ros2 bag record -s mcap` would have written.

Profile `ros2`, one `ros2msg` schema per type with its full definition text
(`snn_nav.bags.schema`), channels in `cdr` with rosbag2's `offered_qos_profiles`
metadata, zstd or lz4 chunks. Messages arrive already serialized (rclpy's
`serialize_message`, or a subscription with `raw=True`): `mcap_ros2`'s own encoder
cannot encode fixed-size arrays such as Odometry's covariance.

Losing nothing when stopped: the open chunk is written out and the file flushed once
messages have waited `flush_period_s` (`flush_if_due`, called by `write` and by the
recorder's timer) and whenever it holds `chunk_size_bytes`, so a SIGKILL leaves a
file whose earlier chunks a streaming reader (`snn_nav.bags.reader`) reads back. A
write that fails (a full disk) truncates the file to the last whole record and raises
`DiskFullError` saying how many messages the file keeps.
"""
import errno
import os
import time
from contextlib import suppress
from pathlib import Path

import yaml
from mcap.writer import CompressionType, Writer

from snn_nav import __version__
from snn_nav.bags.schema import ros2msg_definition

COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}
PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
# The mcap library never cuts a chunk by itself: BagWriter decides, so it knows
# exactly which messages are on disk.
_NEVER = 2 ** 62


class BagWriteError(RuntimeError):
    """The bag cannot be written; the message names the file and the cause."""


class DiskFullError(BagWriteError):
    """The disk filled while writing; the file holds what was flushed before."""


class _FileSink:
    """An unbuffered output stream that never leaves half a write in the file.

    The mcap writer hands it whole records; a write that fails part way is cut
    back off, so the file always ends on a record boundary.
    """

    def __init__(self, fd):
        self.fd = fd
        self.position = 0

    def write(self, data):
        view = memoryview(data)
        start = self.position
        try:
            while view:
                written = os.write(self.fd, view)
                view = view[written:]
                self.position += written
        except OSError:
            with suppress(OSError):          # a device (/dev/full) cannot be truncated
                os.ftruncate(self.fd, start)
            self.position = start
            raise
        return len(data)

    def tell(self):
        return self.position

    def flush(self):
        """Nothing is buffered here: every write has reached the kernel."""


def _duration(ns):
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def offered_qos(history='keep_last', depth=10, reliability='reliable', durability='volatile',
                liveliness='automatic', deadline_ns=0, lifespan_ns=0,
                liveliness_lease_duration_ns=0, avoid_ros_namespace_conventions=False):
    """One publisher's QoS as rosbag2 (Jazzy) lists it in `offered_qos_profiles`.

    Policies are rclpy's names in lower case ('transient_local'); 0 ns is the RMW's
    'unspecified' duration.
    """
    return {'history': history, 'depth': depth, 'reliability': reliability,
            'durability': durability, 'deadline': _duration(deadline_ns),
            'lifespan': _duration(lifespan_ns), 'liveliness': liveliness,
            'liveliness_lease_duration': _duration(liveliness_lease_duration_ns),
            'avoid_ros_namespace_conventions': avoid_ros_namespace_conventions}


class BagWriter:
    """Writes serialized ROS 2 messages into one MCAP file (a context manager)."""

    def __init__(self, path, compression='zstd', chunk_size_bytes=1 << 20,
                 flush_period_s=1.0):
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression {compression!r}: expected one of '
                             f'{", ".join(COMPRESSIONS)}')
        if flush_period_s <= 0 or chunk_size_bytes <= 0:
            raise ValueError('flush_period_s and chunk_size_bytes must be positive, got '
                             f'{flush_period_s} and {chunk_size_bytes}')
        self.path = Path(path)
        self.chunk_size_bytes = chunk_size_bytes
        self.flush_period_s = flush_period_s
        try:
            fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as error:
            raise BagWriteError(f'cannot write bag {self.path}: {error.strerror}') from None
        self._sink = _FileSink(fd)
        self._writer = Writer(self._sink, chunk_size=_NEVER,
                              compression=COMPRESSIONS[compression])
        self._schema_ids = {}
        self._channels = {}          # topic -> (channel id, type name)
        self._sequences = {}         # channel id -> last sequence number
        self.message_count = 0
        self.flushed_message_count = 0
        self._pending_bytes = 0
        self._last_flush_s = time.monotonic()
        self.closed = False
        self._guarded(self._writer.start, PROFILE, f'snn_nav {__version__} bag_writer')

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if not self.closed:
            self.close()

    @property
    def topics(self):
        """{topic: type name} of the channels added so far."""
        return {topic: type_name for topic, (_, type_name) in self._channels.items()}

    def add_topic(self, topic, type_name, offered_qos_profiles=(), type_hash=''):
        """Declare `topic` of `type_name` ('pkg/msg/Type'); once per topic.

        `offered_qos_profiles`: its publishers' `offered_qos(...)` dicts, which a player
        needs to offer the same QoS again (a latched topic must be replayed latched).
        """
        profiles = list(offered_qos_profiles)
        metadata = {'offered_qos_profiles':
                    yaml.safe_dump(profiles, sort_keys=False) if profiles else ''}
        if type_hash:
            metadata['topic_type_hash'] = type_hash
        self.add_channel(topic, type_name, metadata)

    def add_channel(self, topic, type_name, metadata, definition=None):
        """Declare `topic` with its channel's metadata as it is (rosbag2's keys), and the
        type's definition text (default: the installed .msg files'); once per topic."""
        if topic in self._channels:
            known = self._channels[topic][1]
            if known != type_name:
                raise ValueError(f'topic {topic}: already recorded as {known}, not {type_name}')
            return
        if type_name not in self._schema_ids:
            text = ros2msg_definition(type_name) if definition is None else definition
            self._schema_ids[type_name] = self._guarded(
                self._writer.register_schema, type_name, SCHEMA_ENCODING, text.encode())
        channel_id = self._guarded(self._writer.register_channel, topic, MESSAGE_ENCODING,
                                   self._schema_ids[type_name], dict(metadata))
        self._channels[topic] = (channel_id, type_name)
        self._sequences[channel_id] = 0

    def write(self, topic, data, log_time_ns, publish_time_ns=None):
        """Add one CDR-serialized message of an added topic, stamped in nanoseconds."""
        if self.closed:
            raise BagWriteError(f'bag {self.path} is closed')
        if topic not in self._channels:
            raise ValueError(f'topic {topic}: not added to bag {self.path} (add_topic first)')
        channel_id = self._channels[topic][0]
        self._sequences[channel_id] += 1
        self._guarded(self._writer.add_message, channel_id, int(log_time_ns), bytes(data),
                      int(log_time_ns if publish_time_ns is None else publish_time_ns),
                      self._sequences[channel_id])
        self.message_count += 1
        self._pending_bytes += len(data)
        if self._pending_bytes >= self.chunk_size_bytes:
            self.flush()
        else:
            self.flush_if_due()

    def flush_if_due(self):
        """Flush when messages have waited `flush_period_s`: call it also when idle."""
        if (self.message_count > self.flushed_message_count
                and time.monotonic() - self._last_flush_s >= self.flush_period_s):
            self.flush()

    def flush(self):
        """Write the open chunk out, so that everything so far survives a SIGKILL."""
        self._guarded(self._writer.flush)
        self.flushed_message_count = self.message_count
        self._pending_bytes = 0
        self._last_flush_s = time.monotonic()

    def close(self):
        """Write the last chunk and the summary (indexes, statistics) and close the file."""
        if self.closed:
            return
        self._guarded(self._writer.finish)
        self.flushed_message_count = self.message_count
        self.closed = True
        os.close(self._sink.fd)

    def _guarded(self, write, *args):
        """Run one mcap writer call; on an OS error close what is on disk and say so."""
        try:
            return write(*args)
        except OSError as error:
            self.closed = True
            os.close(self._sink.fd)
            kept = (f'the file keeps {self.flushed_message_count} of the {self.message_count} '
                    'messages recorded, without a summary (`snn-nav analyze` reads it; '
                    '`snn-nav recover` makes it whole)')
            if error.errno in (errno.ENOSPC, errno.EDQUOT):
                raise DiskFullError(f'disk full writing bag {self.path}: {kept}') from None
            raise BagWriteError(f'writing bag {self.path} failed ({error.strerror}): '
                                f'{kept}') from None

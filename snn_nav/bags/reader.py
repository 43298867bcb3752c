"""Reads an MCAP bag front to back, so that a bag cut short (SIGKILL, full disk) still reads.

A seeking reader (mcap_ros2, rosbags) needs the summary at the end of the file; this
reader streams the records instead and stops at the first incomplete one, keeping
every whole chunk before it. Messages come back in log-time order, still serialized;
`Bag.decode` turns one into an object with the message's fields (mcap_ros2's dynamic
CDR decoder, built from the schema in the bag: no ROS installation needed).
"""
import struct
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import EndOfFile, InvalidMagic
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory


class BagReadError(RuntimeError):
    """The file is not an MCAP bag this project can read; the message says why."""


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


@dataclass
class Bag:
    path: Path
    profile: str
    complete: bool                      # False: no summary (the recording was cut short)
    topics: dict                        # topic -> type name
    metadata: dict                      # topic -> its channel's metadata (rosbag2's keys)
    messages: list                      # BagMessage, in log-time order
    _schemas: dict = field(default_factory=dict, repr=False)   # type name -> Schema
    _decoders: dict = field(default_factory=dict, repr=False)

    @property
    def offered_qos(self):
        """topic -> rosbag2's offered_qos_profiles YAML text ('' where not recorded)."""
        return {topic: metadata.get('offered_qos_profiles', '')
                for topic, metadata in self.metadata.items()}

    def definition(self, type_name):
        """The ros2msg definition text the bag's schema of `type_name` holds."""
        return self._schemas[type_name].data.decode()

    def of(self, topic):
        """The messages of one topic, in log-time order."""
        return [m for m in self.messages if m.topic == topic]

    def decode(self, message):
        """The message's fields as an object (attribute access, like the ROS type)."""
        if message.type_name not in self._decoders:
            schema = self._schemas[message.type_name]
            self._decoders[message.type_name] = DecoderFactory().decoder_for('cdr', schema)
        return self._decoders[message.type_name](message.data)


def read_bag(path, topics=None):
    """The bag at `path` (only `topics`, if given); BagReadError names the problem."""
    path = Path(path)
    try:
        stream = path.open('rb')
    except OSError as error:
        raise BagReadError(f'cannot read bag {path}: {error.strerror}') from None
    schemas, channels, messages = {}, {}, []
    profile, complete = None, False
    with stream:
        records = StreamReader(stream).records
        try:
            for record in records:
                if profile is None:
                    profile = getattr(record, 'profile', '')
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    if topics is None or channel.topic in topics:
                        messages.append((record, channel))
                elif isinstance(record, Footer):
                    complete = True
        except InvalidMagic:
            raise BagReadError(f'bag {path}: not an MCAP file') from None
        except (EndOfFile, struct.error):
            pass        # cut short: keep the whole records before the cut
    if profile is None:
        raise BagReadError(f'bag {path}: no MCAP header (empty or not an MCAP file)')
    for channel in channels.values():
        schema = schemas.get(channel.schema_id)
        if channel.message_encoding != 'cdr' or schema is None or schema.encoding != 'ros2msg':
            raise BagReadError(f'bag {path}: topic {channel.topic} is not a ROS 2 topic '
                               f'(encoding {channel.message_encoding!r})')
    messages.sort(key=lambda pair: pair[0].log_time)
    return Bag(
        path=path, profile=profile, complete=complete,
        topics={c.topic: schemas[c.schema_id].name for c in channels.values()},
        metadata={c.topic: dict(c.metadata) for c in channels.values()},
        messages=[BagMessage(c.topic, schemas[c.schema_id].name, r.log_time, r.publish_time,
                             r.data) for r, c in messages],
        _schemas={s.name: s for s in schemas.values()})

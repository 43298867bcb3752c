"""When each message of a bag is replayed (no ROS here): `ros2 bag play`'s timeline.

Message i goes out (log_time_i - log_time_0) / rate seconds after the first, so
rate 2 plays twice as fast and the gaps between messages keep their proportions.
A bag without /clock gets one from its log times (the sim time each message was
logged at), so that subscribers with use_sim_time follow the replay.
"""
import math
from typing import NamedTuple

CLOCK_TOPIC = '/clock'
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'


class Playback(NamedTuple):
    delay_s: float          # after the start of the replay
    message: object         # a reader.BagMessage
    clock_ns: int | None    # a /clock to publish first (log time), when the bag has none


def check_rate(rate):
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ValueError(f'--rate must be a positive number, got {rate!r}')


def selected_topics(bag, topics=None):
    """The bag's topics to replay: all, or `topics` (each must be in the bag)."""
    if not topics:
        return dict(bag.topics)
    missing = [topic for topic in topics if topic not in bag.topics]
    if missing:
        raise ValueError(f'--topics: {", ".join(missing)} not in bag {bag.path} (it has '
                         f'{", ".join(sorted(bag.topics))})')
    return {topic: bag.topics[topic] for topic in topics}


def playback(bag, rate=1.0, topics=None):
    """[Playback] of the selected topics, in log-time order."""
    check_rate(rate)
    chosen = selected_topics(bag, topics)
    messages = [message for message in bag.messages if message.topic in chosen]
    if not messages:
        return []
    start_ns = messages[0].log_time_ns
    make_clock = CLOCK_TOPIC not in bag.topics
    plan, last_clock_ns = [], None
    for message in messages:
        clock_ns = None
        if make_clock and message.log_time_ns != last_clock_ns:
            clock_ns = last_clock_ns = message.log_time_ns
        plan.append(Playback((message.log_time_ns - start_ns) / 1e9 / rate, message, clock_ns))
    return plan

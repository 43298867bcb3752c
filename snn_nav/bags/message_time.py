"""The time a recorded message is logged at: the time the message itself carries.

A bag logged at wall-clock receive times would squeeze or stretch a simulated run by
however fast the simulator happened to go; logged at message time it replays at sim
speed. Messages that begin with a stamp (a `std_msgs/Header`, or
`rosgraph_msgs/Clock`'s `builtin_interfaces/Time`) carry it in their first 8 CDR bytes;
a message without one (String, Twist, Float32MultiArray) is logged at the latest
stamp seen before it, which is what `ros2 bag record --use-sim-time` does with /clock.
A zero stamp means "not set" and is treated as no stamp; a negative one (a Time with
negative seconds) is a ValueError: MCAP log times count from 0.
"""
from snn_nav.bags.schema import ros2msg_definition
from snn_nav.wire.cdr import leading_stamp_ns

STAMP_TYPES = ('std_msgs/Header', 'builtin_interfaces/Time')


def leads_with_stamp(type_name):
    """Whether the first field of `type_name` is a Header or a builtin Time."""
    for line in ros2msg_definition(type_name).splitlines():
        line = line.split('#', 1)[0].split()
        if line:
            return line[0] in STAMP_TYPES
    return False


class MessageClock:
    """Gives each recorded message its log time; remembers which types carry a stamp."""

    def __init__(self):
        self.latest_ns = 0
        self._stamped = {}

    def time_ns(self, type_name, data):
        """The log time of one serialized message of `type_name` ('pkg/msg/Type')."""
        if type_name not in self._stamped:
            self._stamped[type_name] = leads_with_stamp(type_name)
        stamp_ns = leading_stamp_ns(data, type_name) if self._stamped[type_name] else 0
        if stamp_ns < 0:
            raise ValueError(f'{type_name}: stamp {stamp_ns} ns is before 0, no log time')
        if stamp_ns == 0:
            return self.latest_ns
        self.latest_ns = max(self.latest_ns, stamp_ns)
        return stamp_ns

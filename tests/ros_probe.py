"""A test's own node on the graph: subscribe, publish, wait for a condition."""
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor


# Fast DDS 2.14 (Jazzy) can hang destroying a participant while it handles another
# participant's goodbye: the destroy (rmw destroy_participant, in set_listener) waits for
# a discovery callback (onReaderDiscovery of a removed endpoint) that is itself blocked
# on a lock. A process that exits just before the probe does leaves its goodbye in
# flight, so the probe first lets it be handled.
SETTLE_S = 0.5


class Probe:
    """rclpy in a private context on `domain_id`; use as a context manager.

    A test ends (or waits for) the processes it stops inside the block; the probe then
    spins SETTLE_S before it destroys its node.
    """

    def __init__(self, domain_id, name='probe'):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.spin_for(SETTLE_S)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def collect(self, kind, topic, qos):
        """Keep every message of `topic` in self.received[topic]."""
        self.received[topic] = []
        self.node.create_subscription(kind, topic, self.received[topic].append, qos)

    def spin_until(self, condition, timeout_s, what):
        deadline = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > deadline:
                raise AssertionError(f'timed out after {timeout_s} s waiting for {what}')
            self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

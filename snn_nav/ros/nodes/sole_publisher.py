"""A node says so when a topic it should hear from one publisher alone gets another.

The sim takes /cmd_vel from its session's controller only, and the nodes of the loop
take their steps from the sim only. A second session on the same graph (the same
ROS_DOMAIN_ID and namespace), or any other node publishing beside them, would feed
them commands or steps that are not their session's. The launcher refuses to start
on such a graph (snn_nav.ros.graph_check); this watch catches one that appears later:
on a slow timer it counts each topic's publishers and warns once each time the count
rises above one, naming the publishing nodes. The node goes on (what it cannot read,
it skips); only the user can separate the sessions.
"""
WATCH_PERIOD_S = 2.0


def node_names(infos):
    """The full names of the nodes of endpoint infos (rclpy's TopicEndpointInfo)."""
    return sorted(f'{info.node_namespace.rstrip("/")}/{info.node_name}' for info in infos)


class SolePublisherWatch:
    """Warns when a topic of `topics` (names as `node` uses them) has more publishers
    than ever before, and more than one."""

    def __init__(self, node, topics, period_s=WATCH_PERIOD_S):
        self.node = node
        self.warned_count = {node.resolve_topic_name(topic): 1 for topic in topics}
        node.create_timer(period_s, self.check)

    def check(self):
        for topic, warned_count in self.warned_count.items():
            count = self.node.count_publishers(topic)
            if count <= warned_count:
                continue
            self.warned_count[topic] = count
            names = node_names(self.node.get_publishers_info_by_topic(topic))
            self.node.get_logger().warning(
                f'{topic} has {count} publishers ({", ".join(names)}) where this node '
                'expects one: another session or node publishes beside this one; it '
                'goes on, but keep sessions apart with --namespace or ROS_DOMAIN_ID')

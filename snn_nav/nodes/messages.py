"""The nodes' ROS vocabulary: the wire format of `snn_nav.wire` and the QoS of each topic.

Topic names and message <-> core conversions live in the core (`snn_nav.wire`, no
rclpy) so that analysis can read bags with them; they are re-exported here next to the
QoS profiles, which need rclpy, so a node reads all of it through one module.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from snn_nav.wire import *  # noqa: F403 (the wire format, as the nodes' `m.` namespace)

# Per-step streams: reliable and keep-all, so lockstep never loses a step; a
# qos_profile_sensor_data (best effort) subscriber still connects to a reliable writer.
STREAM_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL,
                        durability=DurabilityPolicy.VOLATILE)
# Latched: a late joiner (or a bag) gets the last message.
LATCHED_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, depth=1,
                         history=HistoryPolicy.KEEP_LAST,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# /reward: one message per step; latched so that a controller that joins after the
# reward node answered the start-up observation still gets that reward. Nothing moves
# until every node of the loop is up, so the latched message is always the current
# step's. Readers keep every message (two arrive back to back when a trial ends).
REWARD_WRITER_QOS = LATCHED_QOS
REWARD_READER_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                               history=HistoryPolicy.KEEP_ALL,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)

# viewer_node: Serves every topic of the running stack to Foxglove, live.
# Load with: viewer_node --ros-args --params-file config/viewer_node.yaml
viewer:
  ros__parameters:
    # [HOST:]PORT of the Foxglove WebSocket server (no authentication: another host than 127.0.0.1 is warned of)
    address: 127.0.0.1:8765
    # topics never served
    exclude_topics: [/rosout, /parameter_events]
    # seconds between looks at the graph for new topics
    discovery_period_s: 0.1
    # messages a subscription keeps while the node is busy (older ones are dropped, never waited for)
    queue_depth: 100
    # inherit (threads as started) | loop_roles (SCHED_BATCH where the node's role in the loop says)
    thread_scheduling: inherit

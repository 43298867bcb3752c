# reward_node: Per-step rewards of every synapse group of an SNN method.
# Load with: reward_node --ros-args --params-file config/reward_node.yaml
reward:
  ros__parameters:
    # SNN preset whose reward settings apply: S1 | S2 | S3 | S4
    method: S4
    # YAML of overrides of the preset (empty: none)
    config: ''
    # wait this long before each reward (fault injection: lockstep must not depend on timing)
    added_latency_s: 0.0
    # inherit (threads as started) | loop_roles (SCHED_BATCH where the node's role in the loop says)
    thread_scheduling: inherit

# S4x's departures for rooms with structure (doorways, pillar fields, corridors; model.md
# sections 10.1 and 10.3), on top of goal_seeking: each field's reason is in config.py
# and in model.md, its ablation `snn-nav reproduce --ablation structured_rooms`.
network:
  ultrasonic_code: graded          # a near beam fires by how near, not by its interval
  # the target's drive weakens as an obstacle nearer than the target nears
  target_near_obstacle: fade_beyond_target
reward:
  side_rule: nearest_reading       # the paper's rule: the network sees the readings now
plasticity:
  normalization: incoming_sum      # learning moves a neuron's drive, cannot grow it

"""The SNN engine floor: neurons, plasticity, rewards, the agent and its config (no ROS)."""

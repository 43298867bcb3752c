"""The experiments floor: session protocol, Q-learning, sweeps, tuning, stats, plots (no ROS)."""

"""The ROS floor, the top one: nodes, launcher, thread scheduling (the only rclpy imports)."""

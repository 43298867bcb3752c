"""ROS 2 nodes: thin adapters from topics to the core (the only rclpy imports)."""

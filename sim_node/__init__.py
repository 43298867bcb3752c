"""The simulated world: pymunk arena, robot, sensors and scenarios (no ROS here)."""

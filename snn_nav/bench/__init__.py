"""The benchmarks floor: the engine against Brian2, ROS in the loop against one process."""

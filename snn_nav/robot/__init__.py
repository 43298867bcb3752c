"""The robot bridge's logic, plain Python: what plays the simulator's part for a robot."""

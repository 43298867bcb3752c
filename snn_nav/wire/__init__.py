"""The wire-format floor: topics, CDR readers and writers, lockstep matching (no rclpy)."""

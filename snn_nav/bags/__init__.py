"""The bags floor: MCAP writing and reading, schemas, replay timelines, analysis (no rclpy)."""

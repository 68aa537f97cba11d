"""Recordings: the MCAP writer, readers, recovery, the replay schedule (pure: no rclpy).
"""

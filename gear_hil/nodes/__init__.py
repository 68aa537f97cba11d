"""The rclpy nodes of gear_hil and what every node shell shares: the runner, the peer gate, real-time helpers.
"""

"""Test-session isolation: a ROS domain of its own, discovery on localhost only.

Set before anything imports rclpy, so every node and process started by the suite stays
off other sessions' DDS traffic.
"""

import os

os.environ['ROS_DOMAIN_ID'] = str(110 + os.getpid() % 100)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)

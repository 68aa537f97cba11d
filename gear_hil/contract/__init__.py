"""Interface contract v1: topic names and types, QoS, message <-> array conversion, node parameters.

:mod:`~gear_hil.contract.topics` and :mod:`~gear_hil.contract.node_params` are pure;
:mod:`~gear_hil.contract.messages` and :mod:`~gear_hil.contract.ros_params` use rclpy.
"""

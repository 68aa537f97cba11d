"""The ``gear-hil`` command: :mod:`~gear_hil.cli.main` and one module per verb (no rclpy at import).
"""

"""gear_hil: shared pieces of the active landing-gear HIL stack.

This package holds what the cores and nodes share: parameter validation, errors,
the offline simulator and the command-line tool. Importing it never imports rclpy.
"""

__version__ = '0.1.0'

"""gear_control: per-gear PID controllers of the active landing gear (pure numpy core).

Never imports rclpy; time enters only as the sample period ``dt_s``.
"""

from gear_control.errors import ControlError, MeasurementError, ShapeMismatchError
from gear_control.params import (
    ANTI_WINDUP_CHOICES,
    ControllerParams,
    MAIN_GAINS,
    NOSE_GAINS,
    PidGains,
    PidParams,
)
from gear_control.pid import DiscretePid
from gear_control.safety import Decision, SafeController, SafetyParams

__all__ = [
    'ANTI_WINDUP_CHOICES',
    'ControlError',
    'ControllerParams',
    'Decision',
    'DiscretePid',
    'MAIN_GAINS',
    'MeasurementError',
    'NOSE_GAINS',
    'PidGains',
    'PidParams',
    'SafeController',
    'SafetyParams',
    'ShapeMismatchError',
]

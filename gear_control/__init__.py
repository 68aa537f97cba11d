# Copyright 2026 gear_hil maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""gear_control: per-gear PID controllers of the active landing gear (pure numpy core).

Never imports rclpy; time enters only as the sample period ``dt_s``.
"""

from gear_control.errors import ControlError, MeasurementError, ShapeMismatchError
from gear_control.params import (ANTI_WINDUP_CHOICES, ControllerParams, MAIN_GAINS, NOSE_GAINS,
                                 PidGains, PidParams)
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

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

"""The rows of the RMS table every command prints (pure: no imports).

``gear-hil simulate``, ``run``, ``analyze``, ``report`` and ``paper`` list the same nine
responses in the same order. Their keys are the dotted keys of ``gear-hil simulate
--json``'s ``rms`` and of :data:`gear_hil.analysis.signals.RESPONSES`, their units those of the
signals in :data:`gear_hil.analysis.signals.SIGNALS`.
"""

from __future__ import annotations

from typing import Mapping

__all__ = ['ROWS', 'get']

ROWS = [  # (JSON key, label, unit)
    ('bounce_accel', 'bounce acceleration', 'm/s^2'),
    ('pitch_accel', 'pitch acceleration', 'rad/s^2'),
    ('roll_accel', 'roll acceleration', 'rad/s^2'),
    ('bounce_disp', 'bounce displacement', 'm'),
    ('pitch_disp', 'pitch displacement', 'rad'),
    ('roll_disp', 'roll displacement', 'rad'),
    ('strut_travel.nose', 'strut travel, nose', 'm'),
    ('strut_travel.left_main', 'strut travel, left main', 'm'),
    ('strut_travel.right_main', 'strut travel, right main', 'm'),
]


def get(table: Mapping, key: str):
    """Return the value of a dotted ``key`` (``strut_travel.nose``) in a nested table."""
    for part in key.split('.'):
        table = table[part]
    return table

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

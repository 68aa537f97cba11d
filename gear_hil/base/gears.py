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

"""The three gears and the valve's safe position: what every layer agrees on (pure)."""

from __future__ import annotations

__all__ = ['GEARS', 'SAFE_VALVE_M', 'check_gear']

#: The gears, in the order of every per-gear array: nose, left main, right main.
GEARS: tuple[str, str, str] = ('nose', 'left_main', 'right_main')

#: The valve's safe position (m): the neutral spool, i.e. no active force, the passive
#: gear. A controller that loses or distrusts its strut data commands it, and a plant
#: drives a gear at it when that gear's command is missing, stale or non-finite.
SAFE_VALVE_M = 0.0


def check_gear(gear: str) -> str:
    """Return ``gear`` if it is one of GEARS, else raise ValueError."""
    if gear not in GEARS:
        raise ValueError(f'unknown gear {gear!r} (expected one of {", ".join(GEARS)})')
    return gear

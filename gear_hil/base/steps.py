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

"""Simulation time: step k is stamped t_k = round(k dt) in integer nanoseconds (pure)."""

from __future__ import annotations

__all__ = ['step_of', 'step_time_ns']


def step_time_ns(k: int, dt_s: float) -> int:
    """Stamp of step k: round(k dt) in nanoseconds (exact for dt a whole number of ns)."""
    return int(round(k * dt_s * 1e9))


def step_of(t_ns: int, dt_s: float) -> int:
    """Step index of a stamp: the inverse of :func:`step_time_ns`."""
    return int(round(t_ns / (dt_s * 1e9)))

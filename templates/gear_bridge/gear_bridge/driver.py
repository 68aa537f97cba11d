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

"""The rig driver interface: what the bridge asks of the hardware, and where yours goes.

A driver talks to one rig (three struts, their servo valves, the airframe sensors) in SI
units and the contract's signs (docs/interfaces.md, "Signs and REP 103"). The bridge calls

- :meth:`Driver.open` on ``configure`` (connect, check the hardware; valves stay safe),
- :meth:`Driver.enable` on ``activate`` (valve drive on; still at the safe position),
- :meth:`Driver.read` then :meth:`Driver.write` once per step while active,
- :meth:`Driver.safe`, then :meth:`Driver.disable`, on ``deactivate``, on an error, on
  ``cleanup`` and ``shutdown`` and at any exit,
- :meth:`Driver.close` on ``cleanup``, ``shutdown``, an error and at any exit.

``safe`` must be cheap and never raise: it is the first thing the bridge does when it
stops (the valves neutral at once); ``disable`` then switches the valve drive off. The
valve drive electronics need their own watchdog as well (a crashed process runs no clean-up).

**Your rig's driver**: write a class implementing :class:`Driver` (e.g. in
``gear_bridge/rig_driver.py``) and add it to :data:`DRIVERS` below; then start the bridge
with ``-p driver:=<its name>`` (the ``driver`` parameter accepts the names of
:data:`DRIVERS`; it has no default, so a bridge never runs the fake rig by mistake).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Callable, Sequence


class DriverError(RuntimeError):
    """The hardware refused or failed an operation (the message says which and why)."""


@dataclass(frozen=True)
class Sample:
    """One measurement of the rig, all at the same instant (the step's stamp).

    Per gear, in the order nose, left_main, right_main. Quantities the rig cannot measure
    (e.g. the unsprung masses) carry the driver's best estimate: the contract needs them.
    """

    #: Strut travel s (m, + = strut extended), a deviation from static equilibrium.
    travel_m: Sequence[float]
    #: Strut velocity (m/s), the rate of ``travel_m``.
    velocity_m_per_s: Sequence[float]
    #: Active strut force Q (N, + = extra strut tension) applied over the last step.
    force_n: Sequence[float]
    #: Airframe positions: bounce (m), pitch (rad), roll (rad), the 3 unsprung masses (m).
    airframe_position: Sequence[float]
    #: Their velocities (m/s or rad/s), in the same order.
    airframe_velocity: Sequence[float]
    #: Fuselage accelerations at the centre of gravity: bounce (m/s^2), pitch, roll (rad/s^2).
    bounce_accel_m_per_s2: float
    pitch_accel_rad_per_s2: float
    roll_accel_rad_per_s2: float
    #: Vertical acceleration at each gear's attachment (m/s^2, up, gravity removed), or
    #: None for a rig without those accelerometers (the IMU topics are then not published).
    attachment_accel_m_per_s2: Sequence[float] | None = None
    #: The rig's emergency stop is engaged (reported on /diagnostics as an ERROR).
    estop: bool = False


class Driver(abc.ABC):
    """The hardware of one rig, as the bridge uses it (see the module docstring)."""

    @abc.abstractmethod
    def open(self) -> None:  # noqa: A003 - the driver verb of ros2_control (on_configure)
        """Connect to the hardware and check it; the valves stay at the safe position."""

    @abc.abstractmethod
    def enable(self) -> None:
        """Switch the valve drive on (the valves at the safe position until written)."""

    @abc.abstractmethod
    def read(self) -> Sample:
        """Return the measurement of this step (called first in each step)."""

    @abc.abstractmethod
    def write(self, valve_m: Sequence[float]) -> None:
        """Drive the three valves' spools to ``valve_m`` (m), already checked and clipped."""

    @abc.abstractmethod
    def safe(self) -> None:
        """Put every valve at the safe position (neutral, 0 m) at once; never raise."""

    @abc.abstractmethod
    def disable(self) -> None:
        """Switch the valve drive off (after :meth:`safe`); :meth:`enable` may follow."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the hardware (after :meth:`safe` and :meth:`disable`)."""


def _fake(dt_s: float) -> Driver:
    from gear_bridge.fake_driver import FakeDriver

    return FakeDriver(dt_s)


#: The drivers the ``driver`` parameter can name: a factory of the step ``dt_s``.
#: Add your rig's driver here, e.g. ``'my_rig': lambda dt_s: MyRigDriver(...)``.
DRIVERS: dict[str, Callable[[float], Driver]] = {
    'fake': _fake,
}


def make_driver(name: str, dt_s: float) -> Driver:
    """Return the driver called ``name`` for steps of ``dt_s``."""
    try:
        factory = DRIVERS[name]
    except KeyError:
        raise DriverError(f'unknown driver {name!r}; known: {", ".join(DRIVERS)}') from None
    return factory(dt_s)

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

"""A driver without hardware: gear_sim's airframe and servo valves on a flat runway.

It behaves as a rig would, for tests and for trying the bridge out: the strut force
follows the valve (Q = -K l|l|, the contract's porting), the airframe moves with it, and
time passes one step per :meth:`FakeDriver.write` (on a rig, the physics does not wait
for the bridge). It keeps the driver's rules: nothing moves before :meth:`~FakeDriver.open`,
the valves stay neutral until :meth:`~FakeDriver.enable` (the valve drive on),
:meth:`~FakeDriver.safe` puts them neutral at once and holds them there until enabled
again, :meth:`~FakeDriver.disable` switches the drive off.
"""

from __future__ import annotations

from typing import Sequence

from gear_bridge.driver import Driver, DriverError, Sample
from gear_sim import AirframePlant, OUTPUTS, ROW
from gear_sim.model import N_STATE
from gear_sim.params import PlantParams
import numpy as np


class FakeDriver(Driver):
    """gear_sim's plant as a rig: the paper's airframe, ideal valves, a flat runway."""

    def __init__(self, dt_s: float, params: PlantParams | None = None):
        self.dt_s = dt_s
        self.params = PlantParams() if params is None else params
        self.plant: AirframePlant | None = None
        self.enabled = False  # the valve drive is on
        self.held_safe = True  # the valves held neutral (safe) until enabled again
        self._valve_m = np.zeros(3)
        self._flat = np.zeros(3)

    def open(self) -> None:  # noqa: A003 - the driver verb of ros2_control (on_configure)
        """Build the plant at static equilibrium."""
        self.plant = AirframePlant(self.params, self.dt_s)
        self.enabled, self.held_safe = False, True
        self._valve_m[:] = 0.0

    def enable(self) -> None:
        """Switch the valve drive on: the valves follow the commands."""
        self._require_open('enable')
        self.enabled, self.held_safe = True, False

    def read(self) -> Sample:
        """Return the plant's sample at the current step."""
        plant = self._require_open('read')
        travel, velocity = plant.strut()
        force = plant.active_force()
        row = np.zeros(ROW)  # [x_k, w_(k-1)]: the state now, the force held until now
        row[:N_STATE], row[ROW - 3:] = plant.state, force
        signals = dict(zip(OUTPUTS, plant.outputs(row).values.tolist()))
        return Sample(
            travel_m=travel.tolist(), velocity_m_per_s=velocity.tolist(),
            force_n=force.tolist(), airframe_position=plant.state[:6].tolist(),
            airframe_velocity=plant.state[6:N_STATE].tolist(),
            bounce_accel_m_per_s2=signals['bounce_accel_m_per_s2'],
            pitch_accel_rad_per_s2=signals['pitch_accel_rad_per_s2'],
            roll_accel_rad_per_s2=signals['roll_accel_rad_per_s2'],
            attachment_accel_m_per_s2=plant.attachment_accel_of(row).tolist())

    def write(self, valve_m: Sequence[float]) -> None:
        """Hold ``valve_m`` over the next step (neutral until enabled) and take the step."""
        plant = self._require_open('write')
        self._valve_m[:] = valve_m if self.enabled and not self.held_safe else 0.0
        plant.step(self._valve_m, self._flat, self._flat)

    def safe(self) -> None:
        """Neutral valves from now on, until enabled again."""
        self.held_safe = True
        self._valve_m[:] = 0.0

    def disable(self) -> None:
        """Switch the valve drive off (the valves neutral)."""
        self.safe()
        self.enabled = False

    def close(self) -> None:
        """Drop the plant."""
        self.disable()
        self.plant = None

    def _require_open(self, what: str) -> AirframePlant:
        if self.plant is None:
            raise DriverError(f'cannot {what}: the fake rig is not open')
        return self.plant

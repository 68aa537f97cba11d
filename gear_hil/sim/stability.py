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

"""Closed-loop stability of the active gear, linearised about a valve operating point.

The force law Q = sign K l |l| has slope dQ/dl = 2 sign K |l0| at spool position l0, from 0
at neutral to 2 sign K L at full travel L. The closed loop is checked for every slope in that
range: the discrete plant (ZOH, dt), the three discrete PIDs exactly as stepped, and the
valve's lag and transport delay are assembled into one matrix, and its spectral radius must
be below one. Saturation (a bounded force into an open-loop-stable airframe) and anti-windup
bound the nonlinear loop; the sweep tells which linearisations, if any, are unstable
(docs/model.md, "Proof (f)", for what it finds with the paper's gains).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from gear_control import ControllerParams, DiscretePid
from gear_sim import discretise, geometry_matrix, PlantParams, state_space
from gear_sim.model import N_DOF, N_STATE
import numpy as np
from scipy.linalg import block_diag


def closed_loop_matrix(plant: PlantParams, controller: ControllerParams, dt_s: float,
                       slope_n_per_m) -> np.ndarray:
    """Return the closed-loop state matrix for valve slopes dQ/dl (N/m), one per gear."""
    slope = np.broadcast_to(np.asarray(slope_n_per_m, float), (3,))
    dm = discretise(state_space(plant.airframe), dt_s)
    bq = dm.bd[:, 6:9]
    g_e = -np.hstack([geometry_matrix(plant.airframe), np.zeros((3, N_DOF))])  # e = -s
    pid = DiscretePid.bank(controller, dt_s)
    parts = [pid.linear_state_space(i) for i in range(3)]
    ac = block_diag(*[p[0] for p in parts])
    bc = block_diag(*[p[1] for p in parts])
    cc = block_diag(*[p[2] for p in parts])
    dc = block_diag(*[p[3] for p in parts])
    act = plant.actuator
    nd = int(round(act.transport_delay_s / dt_s))
    tau = act.valve_time_constant_s
    lag = math.exp(-dt_s / tau) if tau > 0.0 else 0.0
    mean_w = tau / dt_s * (1.0 - lag) if tau > 0.0 else 0.0
    # Valve chain states: nd delayed commands (3 each), then the spool (3) if lagged.
    n_v = 3 * nd + (3 if tau > 0.0 else 0)
    nc = ac.shape[0]
    n = N_STATE + nc + n_v
    # Controller output l = cc xi + dc e, with e = g_e x: as a row block over the state.
    l_row = np.zeros((3, n))
    l_row[:, :N_STATE] = dc @ g_e
    l_row[:, N_STATE:N_STATE + nc] = cc
    v0 = N_STATE + nc
    # The command that reaches the spool this step (after the delay line).
    cmd_row = l_row if nd == 0 else np.eye(n)[v0:v0 + 3]
    f = np.zeros((n, n))
    f[N_STATE:v0, :N_STATE] = bc @ g_e
    f[N_STATE:v0, N_STATE:v0] = ac
    if nd:
        for j in range(nd - 1):
            f[v0 + 3 * j:v0 + 3 * j + 3] = np.eye(n)[v0 + 3 * j + 3:v0 + 3 * j + 6]
        f[v0 + 3 * (nd - 1):v0 + 3 * nd] = l_row
    if tau > 0.0:
        s0 = v0 + 3 * nd
        spool = np.eye(n)[s0:s0 + 3]
        f[s0:s0 + 3] = lag * spool + (1.0 - lag) * cmd_row
        force_row = cmd_row + mean_w * (spool - cmd_row)
    else:
        force_row = cmd_row
    f[:N_STATE] += bq @ np.diag(slope) @ force_row
    f[:N_STATE, :N_STATE] += dm.ad
    return f


@dataclass(frozen=True)
class StabilityReport:
    """Spectral radius of the closed loop over the swept valve slopes."""

    spool_m: np.ndarray
    slope_n_per_m: np.ndarray
    spectral_radius: np.ndarray

    @property
    def stable(self) -> bool:
        """True when every swept linearisation has all poles inside the unit circle."""
        return bool(np.all(self.spectral_radius < 1.0))

    @property
    def worst(self) -> tuple[float, float]:
        """(spool position, spectral radius) of the least stable linearisation."""
        i = int(np.argmax(self.spectral_radius))
        return float(self.spool_m[i]), float(self.spectral_radius[i])


def stability_sweep(plant: PlantParams, controller: ControllerParams, dt_s: float,
                    n: int = 60) -> StabilityReport:
    """Sweep the operating spool position over (0, L] on all gears at once."""
    act = plant.actuator
    spool = np.linspace(act.spool_limit_m / n, act.spool_limit_m, n)
    slope = 2.0 * act.force_sign * act.force_per_spool_squared_n_per_m2 * spool
    rho = np.array([np.abs(np.linalg.eigvals(
        closed_loop_matrix(plant, controller, dt_s, s))).max() for s in slope])
    return StabilityReport(spool, slope, rho)

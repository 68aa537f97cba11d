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

"""The discrete-time plant: one step function for the offline simulator and plant_node.

Stepping is an exact zero-order-hold discretisation of the continuous model:
``[Ad Bd] = expm([[A, B], [0, 0]] dt)``, inputs held over each step. One call of
:meth:`AirframePlant.step` does, for step k:

1. form the input row w_k = [ug_k, ug_dot_k, Q_k], Q_k from the valve command l_k;
2. optionally copy the sample row [x_k, w_k] (the state and inputs *at* t_k) to ``record``;
3. advance x_{k+1} = Ad x_k + Bd w_k.

Every reported signal is a linear function of that row (:data:`OUTPUTS`, :meth:`outputs`),
so a whole recording is turned into signals with one matrix product.
"""

from __future__ import annotations

from dataclasses import dataclass

from gear_hil.base.gears import GEARS
from gear_sim.actuator import ServoValve
from gear_sim.errors import UnstableError
from gear_sim.model import DOF, geometry_matrix, N_DOF, N_INPUT, N_STATE, state_space, StateSpace
from gear_sim.params import PlantParams
import numpy as np
from scipy.linalg import expm

ROW = N_STATE + N_INPUT  # length of a sample row [x, w]


@dataclass(frozen=True)
class DiscreteModel:
    """x_{k+1} = ad x_k + bd w_k, exact for inputs held over [t_k, t_k + dt)."""

    ad: np.ndarray
    bd: np.ndarray
    dt_s: float


def discretise(ss: StateSpace, dt_s: float) -> DiscreteModel:
    """Zero-order-hold discretisation with the matrix exponential."""
    if not (isinstance(dt_s, (int, float)) and dt_s > 0.0 and np.isfinite(dt_s)):
        raise ValueError(f'dt_s must be a finite number > 0, got {dt_s!r}')
    n, m = ss.b.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n], blk[:n, n:] = ss.a, ss.b
    e = expm(blk * dt_s)
    return DiscreteModel(e[:n, :n], e[:n, n:], float(dt_s))


_UNITS = {'bounce': 'm', 'pitch': 'rad', 'roll': 'rad'}


def _output_names() -> tuple[str, ...]:
    pos = [f'{d}_{_UNITS.get(d, "m")}' for d in DOF]
    vel = [f'{d}_velocity_{_UNITS.get(d, "m")}_per_s' for d in DOF]
    acc = [f'{d}_accel_{_UNITS.get(d, "m")}_per_s2' for d in DOF]
    return tuple(pos + vel + acc + [f'{g}_strut_m' for g in GEARS]
                 + [f'{g}_strut_rate_m_per_s' for g in GEARS]
                 + [f'{g}_tyre_force_n' for g in GEARS]
                 + [f'{g}_active_force_n' for g in GEARS]
                 + [f'{g}_elevation_m' for g in GEARS]
                 + [f'{g}_elevation_rate_m_per_s' for g in GEARS])


OUTPUTS = _output_names()
"""Named plant signals, SI units in the names. Tyre force is the dynamic tyre load
kt (ug - u_i) + ct (ug_dot - u_i_dot), positive in compression."""


def output_matrix(params: PlantParams) -> np.ndarray:
    """Return Y (len(OUTPUTS) x ROW): signals = row @ Y.T for rows [x, w]."""
    af = params.airframe
    ss = state_space(af)
    g = geometry_matrix(af)
    kt = np.array([gp.tyre_stiffness_n_per_m for gp in af.gears])
    ct = np.array([gp.tyre_damping_n_s_per_m for gp in af.gears])
    y = np.zeros((len(OUTPUTS), ROW))
    y[0:12, 0:12] = np.eye(12)
    y[12:18, :N_STATE] = ss.a[N_DOF:]
    y[12:18, N_STATE:] = ss.b[N_DOF:]
    y[18:21, 0:6] = g
    y[21:24, 6:12] = g
    for i in range(3):
        y[24 + i, 3 + i] = -kt[i]
        y[24 + i, N_STATE + i] = kt[i]
        y[24 + i, 9 + i] = -ct[i]
        y[24 + i, N_STATE + 3 + i] = ct[i]
    y[27:30, N_STATE + 6:] = np.eye(3)
    y[30:36, N_STATE:N_STATE + 6] = np.eye(6)
    return y


@dataclass(frozen=True)
class Signals:
    """Named signals over time: ``values[..., j]`` is ``names[j]``."""

    values: np.ndarray
    names: tuple[str, ...] = OUTPUTS

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.values[..., self.names.index(name)]
        except ValueError:
            raise KeyError(f'unknown signal {name!r}') from None


class AirframePlant:
    """Airframe + servo valves, stepped at a fixed dt (optionally a batch of runs).

    Parameters
    ----------
    params : PlantParams
        Airframe and actuator parameters.
    dt_s : float
        Step, s.
    batch : int, optional
        Number of independent runs stepped together (leading axis of every array).

    """

    def __init__(self, params: PlantParams, dt_s: float, batch: int | None = None):
        self.params = params
        self.model = discretise(state_space(params.airframe), dt_s)
        self.dt_s = self.model.dt_s
        self.shape = () if batch is None else (int(batch),)
        self.valves = ServoValve(params.actuator, dt_s, self.shape + (3,))
        # The sample row [x_k, w_k] and views of its parts: x = [q, qdot], w = [ug, ug_dot, Q].
        self._row = np.zeros(self.shape + (ROW,))
        self._x = self._row[..., :N_STATE]
        self._q = self._row[..., :N_DOF]
        self._qdot = self._row[..., N_DOF:N_STATE]
        self._ug = self._row[..., N_STATE:N_STATE + 3]
        self._ug_dot = self._row[..., N_STATE + 3:N_STATE + 6]
        self._force = self._row[..., N_STATE + 6:]
        self._valve_force = np.zeros(self.shape + (3,))  # contiguous, for the valve ufuncs
        self._next = np.empty(self.shape + (N_STATE,))
        self._phi = np.vstack([self.model.ad.T, self.model.bd.T])
        self._g = geometry_matrix(params.airframe)
        self._g_t = self._g.T
        self._y = output_matrix(params)
        # Fuselage vertical acceleration at the three attachment points: G's fuselage
        # columns applied to the bounce, pitch and roll accelerations of the sample row.
        self._attach = np.ascontiguousarray((self._g[:, :3] @ self._y[12:15]).T)
        self.step_index = 0

    @property
    def time_s(self) -> float:
        """Time of the current sample, t_k = k dt."""
        return self.step_index * self.dt_s

    @property
    def state(self) -> np.ndarray:
        """The state x_k = [q, qdot] (a copy)."""
        return self._x.copy()

    def reset(self, state: np.ndarray | None = None) -> None:
        """Return to static equilibrium (or to ``state``) at t = 0."""
        self._row[...] = 0.0
        if state is not None:
            self._x[...] = state
        self.valves.reset()
        self.step_index = 0

    def strut(self) -> tuple[np.ndarray, np.ndarray]:
        """Strut deflection s (m) and rate (m/s) at t_k, each (..., 3): the sensor sample."""
        return self._q @ self._g_t, self._qdot @ self._g_t

    def active_force(self) -> np.ndarray:
        """Active force Q (N) held over the previous step, (..., 3): the strut sample's Q."""
        return self._force.copy()

    def attachment_accel(self) -> np.ndarray:
        """Fuselage vertical acceleration (m/s^2, up) at each gear's attachment point, (..., 3).

        At t_k, with the previous step's inputs still held (an IMU read with the strut
        sample, before the new command acts). The fuselage's acceleration does not depend
        on the runway inputs, only on the state and the active force.
        """
        return self.attachment_accel_of(self._row)

    def attachment_accel_of(self, row: np.ndarray) -> np.ndarray:
        """Return :meth:`attachment_accel` of a sample row [x_k, w_(k-1)] (ROW,), (3,)."""
        return row @ self._attach

    def strut_deflection(self) -> np.ndarray:
        """Strut deflection s (m) at t_k, (..., 3): ``strut()[0]`` without the rate."""
        return self._q @ self._g_t

    def step(self, valve_command_m, elevation_m, elevation_rate_m_per_s,
             record: np.ndarray | None = None) -> None:
        """Hold the inputs over [t_k, t_k + dt) and advance to t_{k+1}.

        ``record``, if given, receives the sample row [x_k, w_k] (length :data:`ROW`).
        """
        self._ug[...] = elevation_m
        self._ug_dot[...] = elevation_rate_m_per_s
        self._force[...] = self.valves.force(valve_command_m, out=self._valve_force)
        if record is not None:
            record[...] = self._row
        np.matmul(self._row, self._phi, out=self._next)
        self._x[...] = self._next
        self.step_index += 1
        if not self.step_index & 1023 and not np.isfinite(self._next).all():
            raise UnstableError(f'plant state diverged at t = {self.time_s:.3f} s')

    def outputs(self, rows: np.ndarray) -> Signals:
        """Turn sample rows (..., ROW) into named signals."""
        rows = np.asarray(rows, float)
        if rows.shape[-1] != ROW:
            raise ValueError(f'rows must have {ROW} columns, got shape {rows.shape}')
        return Signals(rows @ self._y.T)

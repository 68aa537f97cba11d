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

Any control law with a linearisation (:class:`gear_control.law.LinearLaw`) is checked the
same way (:func:`law_stability`). A law that commands the spool is swept over the valve's
slope, as the PID; a force law inverts the valve with its own model, so unsaturated the
loop gain is sign sign_hat K / K_hat at every operating point, and saturation lowers it: the
sweep scales it over (0, 1] (the describing gain of a saturation).
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math
from typing import Any, Sequence

from gear_control import ControllerParams
from gear_control.errors import LawError
from gear_control.law import CentralisedLinearLaw, LinearLaw
from gear_control.laws import LawSetup
from gear_control.pid import PidLaw
from gear_hil.base.gears import GEARS
from gear_sim import discretise, geometry_matrix, PlantParams, state_space
from gear_sim.model import N_DOF, N_STATE
from gear_sim.plant import output_matrix
import numpy as np

#: Columns of the sample row [x, w] that hold the active force Q (w = [ug, ug_dot, Q]).
_FORCE = slice(N_STATE + 6, N_STATE + 9)


@functools.lru_cache(maxsize=32)
def _discrete(plant: PlantParams, dt_s: float):
    """Return the plant's ZOH model and output matrix (cached: a sweep reuses them)."""
    return discretise(state_space(plant.airframe), dt_s), output_matrix(plant)


def _measurement_rows(plant: PlantParams, name: str, n: int, held: slice | None,
                      dt_s: float) -> np.ndarray:
    """Return the (3, n) rows giving a measured signal of the three gears from the state."""
    g = geometry_matrix(plant.airframe)
    rows = np.zeros((3, n))
    if name == 'stroke_m':
        rows[:, :N_DOF] = g
    elif name == 'stroke_rate_m_per_s':
        rows[:, N_DOF:N_STATE] = g
    elif name == 'active_force_n':
        rows[:, held] = np.eye(3)
    else:  # attachment_accel_m_per_s2: the state and the force held over the last step
        attach = g[:, :3] @ _discrete(plant, dt_s)[1][12:15]
        rows[:, :N_STATE] = attach[:, :N_STATE]
        rows[:, held] = attach[:, _FORCE]
    return rows


def _law_blocks(laws: Sequence[LinearLaw] | CentralisedLinearLaw):
    """Return one law's (a, b, c, d, inputs) for three per-gear laws or a centralised one.

    Three per-gear laws become one block-diagonal law whose inputs are (signal, gear) pairs
    and whose three outputs are the gears' (the products are the same, term by term).
    """
    if isinstance(laws, CentralisedLinearLaw):
        return laws.a, laws.b, laws.c, laws.d, laws.inputs
    if len(laws) != 3:
        raise ValueError(f'one linearised law per gear, got {len(laws)}')
    n = sum(law.a.shape[0] for law in laws)
    m = sum(len(law.inputs) for law in laws)
    a, b, c, d = np.zeros((n, n)), np.zeros((n, m)), np.zeros((3, n)), np.zeros((3, m))
    inputs = []
    k0 = j0 = 0
    for i, law in enumerate(laws):
        size, width = law.a.shape[0], len(law.inputs)
        a[k0:k0 + size, k0:k0 + size] = law.a
        b[k0:k0 + size, j0:j0 + width] = law.b
        c[i, k0:k0 + size] = law.c[0]
        d[i, j0:j0 + width] = law.d[0]
        inputs += [(name, i) for name in law.inputs]
        k0, j0 = k0 + size, j0 + width
    return a, b, c, d, tuple(inputs)


def loop_matrix(plant: PlantParams, laws: Sequence[LinearLaw] | CentralisedLinearLaw,
                dt_s: float, gain) -> np.ndarray:
    """Return the closed-loop state matrix of the plant, its valve chain and the laws.

    ``laws`` holds one linearisation per gear (in :data:`GEARS` order), or one centralised
    law's (:class:`~gear_control.law.CentralisedLinearLaw`), and ``gain`` the force per
    unit of each gear's law output: the valve slope dQ/dl (N/m) for a spool law, the
    dimensionless K / K_hat ratio (scaled by saturation) for a force law. The state is
    [x, the laws' states, the delayed commands, the lagged spools, the held force]; the
    held force is there only when a law measures it or the IMU.
    """
    gain = np.broadcast_to(np.asarray(gain, float), (3,))
    la, lb, lc, ld, inputs = _law_blocks(laws)
    dm = _discrete(plant, dt_s)[0]
    bq = dm.bd[:, 6:9]
    nc = la.shape[0]
    act = plant.actuator
    nd = int(round(act.transport_delay_s / dt_s))
    tau = act.valve_time_constant_s
    lag = math.exp(-dt_s / tau) if tau > 0.0 else 0.0
    mean_w = tau / dt_s * (1.0 - lag) if tau > 0.0 else 0.0
    held_needed = bool({name for name, _ in inputs}
                       & {'active_force_n', 'attachment_accel_m_per_s2'})
    # Valve chain states: nd delayed commands (3 each), then the spool (3) if lagged.
    n_v = 3 * nd + (3 if tau > 0.0 else 0)
    v0 = N_STATE + nc
    h0 = v0 + n_v
    n = h0 + (3 if held_needed else 0)
    held = slice(h0, h0 + 3)
    rows = {name: _measurement_rows(plant, name, n, held, dt_s)
            for name in {name for name, _ in inputs}}
    # The laws: xi' = a xi + b y, u = c xi + d y, y their measurements.
    y = np.vstack([rows[name][i] for name, i in inputs]) if inputs else np.zeros((0, n))
    f = np.zeros((n, n))
    k0 = N_STATE
    f[k0:k0 + nc] = lb @ y
    f[k0:k0 + nc, k0:k0 + nc] += la
    l_row = ld @ y
    l_row[:, k0:k0 + nc] += lc
    # The command that reaches the valve this step (after the delay line).
    cmd_row = l_row if nd == 0 else np.eye(n)[v0:v0 + 3]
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
    force = np.diag(gain) @ force_row
    f[:N_STATE] += bq @ force
    f[:N_STATE, :N_STATE] += dm.ad
    if held_needed:
        f[held] = force
    return f


def closed_loop_matrix(plant: PlantParams, controller: ControllerParams, dt_s: float,
                       slope_n_per_m) -> np.ndarray:
    """Return the closed-loop state matrix for valve slopes dQ/dl (N/m), one per gear."""
    pid = PidLaw.bank([getattr(controller, g) for g in GEARS], dt_s)
    return loop_matrix(plant, [pid.linear_state_space(i) for i in range(3)], dt_s,
                       slope_n_per_m)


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
    rho = np.array([_radius(closed_loop_matrix(plant, controller, dt_s, s)) for s in slope])
    return StabilityReport(spool, slope, rho)


@dataclass(frozen=True)
class LoopStability:
    """A law's linearised closed loop over the swept loop gain.

    ``gain_fraction`` is the fraction of the full loop gain (a spool law: the spool
    operating point over its travel; a force law: the describing gain of the saturation,
    1 unsaturated) and ``spectral_radius`` the closed loop's at each.
    """

    law: str
    dt_s: float
    gain_fraction: np.ndarray
    spectral_radius: np.ndarray

    @property
    def stable(self) -> bool:
        """True when every swept linearisation has all poles inside the unit circle."""
        return bool(np.all(self.spectral_radius < 1.0))

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON summary: worst and full-gain radius, margin, unstable band."""
        i = int(np.argmax(self.spectral_radius))
        worst = float(self.spectral_radius[i])
        bad = self.gain_fraction[self.spectral_radius >= 1.0]
        return {
            'checked': True, 'law': self.law, 'stable': self.stable,
            'spectral_radius': worst, 'at_gain_fraction': float(self.gain_fraction[i]),
            'full_gain_spectral_radius': float(self.spectral_radius[-1]),
            'margin': 1.0 - worst,
            'slowest_decay_rate_per_s': -math.log(worst) / self.dt_s if worst > 0.0 else None,
            'unstable_gain_fractions': ([float(bad.min()), float(bad.max())]
                                        if bad.size else None),
        }

    def describe(self) -> str:
        """Return one line for people: stable or not, and where."""
        doc = self.to_dict()
        if self.stable:
            return (f'linearised loop ({self.law}): stable, spectral radius at most '
                    f'{doc["spectral_radius"]:.6f} (slowest decay '
                    f'{doc["slowest_decay_rate_per_s"]:.3g} 1/s)')
        lo, hi = doc['unstable_gain_fractions']
        return (f'linearised loop ({self.law}): UNSTABLE for loop gains {lo:.3g}-{hi:.3g} of '
                f'full (spectral radius up to {doc["spectral_radius"]:.6f})')


def law_stability(plant: PlantParams, law: LawSetup | None, controller: ControllerParams,
                  dt_s: float, n: int = 60) -> LoopStability | None:
    """Check a law's linearised closed loop (``law`` None: the PID of ``controller``).

    Returns None for a law without ``linear_state_space()`` (nothing to check).
    """
    if law is None or law.spec.law_class is PidLaw:  # the PID's own sweep, as a law's
        rep = stability_sweep(plant, controller if law is None else law.params, dt_s, n)
        return LoopStability('pid', dt_s, rep.spool_m / plant.actuator.spool_limit_m,
                             rep.spectral_radius)
    name = law.name
    if law.spec.centralised:
        lin = _centralised_linearisation(law, dt_s)
        if lin is None:
            return None
        full = np.full(3, _force_law_gain(plant, lin.valve))
    else:
        lin = _per_gear_linearisations(law, dt_s)
        if lin is None:
            return None
        act = plant.actuator
        full = np.array([
            2.0 * act.force_sign * act.force_per_spool_squared_n_per_m2 * act.spool_limit_m
            if m.output == 'spool_m' else _force_law_gain(plant, m.valve) for m in lin])
    fraction = np.linspace(1.0 / n, 1.0, n)
    rho = np.array([_radius(loop_matrix(plant, lin, dt_s, s * full)) for s in fraction])
    return LoopStability(name, dt_s, fraction, rho)


def _force_law_gain(plant: PlantParams, valve) -> float:
    """Return sign sign_hat K / K_hat: the plant's force per unit of a force law's demand."""
    act = plant.actuator
    return (act.force_sign * valve.force_sign * act.force_per_spool_squared_n_per_m2
            / valve.gain_n_per_m2)


def _per_gear_linearisations(law: LawSetup, dt_s: float) -> list[LinearLaw] | None:
    built = law.spec.build(law.params, dt_s)
    laws = [built[g] for g in GEARS]
    if not all(callable(getattr(lw, 'linear_state_space', None)) for lw in laws):
        return None
    try:
        lin = [lw.linear_state_space() for lw in laws]
    except Exception as exc:  # a user's law: one line, naming it
        raise LawError(f'controller {law.name!r}: linear_state_space() raised '
                       f'{type(exc).__name__}: {exc}') from None
    if not all(isinstance(m, LinearLaw) for m in lin):
        raise LawError(f'controller {law.name!r}: linear_state_space() must return a '
                       'LinearLaw')
    return lin


def _centralised_linearisation(law: LawSetup, dt_s: float) -> CentralisedLinearLaw | None:
    built = law.spec.central(law.params, dt_s)
    if not callable(getattr(built, 'linear_state_space', None)):
        return None
    try:
        lin = built.linear_state_space()
    except Exception as exc:  # a user's law: one line, naming it
        raise LawError(f'controller {law.name!r}: linear_state_space() raised '
                       f'{type(exc).__name__}: {exc}') from None
    if not isinstance(lin, CentralisedLinearLaw):
        raise LawError(f'controller {law.name!r}: the linear_state_space() of a centralised '
                       'law must return a CentralisedLinearLaw')
    return lin


def _radius(f: np.ndarray) -> float:
    """Spectral radius; infinite for a matrix that is not finite (a plant beyond floats)."""
    if not np.all(np.isfinite(f)):
        return math.inf
    return float(np.abs(np.linalg.eigvals(f)).max())

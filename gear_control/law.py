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

"""The controller interface: the sample a law answers, the law, and the law's valve model.

A control law serves one gear. For every strut sample it returns the spool command l_k (m)
that the valve holds over [t_k, t_k + dt). Sign conventions are the plant's (docs/model.md,
docs/controllers.md):

- the stroke s is the strut deflection G q, positive as the strut *extends*;
- the active force Q is extra strut *tension*: a positive Q pulls the fuselage down at the
  attachment point and the wheel up;
- the attachment acceleration is the fuselage's vertical acceleration at the gear's
  attachment point, positive up (G's fuselage columns applied to the bounce, pitch and roll
  accelerations), at t_k with the previous step's force still held: what an IMU at the
  attachment point reads when the sample is taken.

A sample's fields are floats for one gear, or arrays of one shape for a bank (a batch of
runs and the three gears on the trailing axis).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Mapping, Protocol, runtime_checkable

from gear_hil.base.params import param, Params
import numpy as np


@dataclass(frozen=True)
class StrutSample:
    """One strut sample at t_k, as the plant (or a rig bridge) publishes it.

    Parameters
    ----------
    stamp_ns : int
        t_k in nanoseconds (simulation time).
    stroke_m : float or numpy.ndarray
        Strut deflection s(t_k) (m), positive in extension.
    stroke_rate_m_per_s : float or numpy.ndarray
        Strut deflection rate (m/s).
    active_force_n : float or numpy.ndarray
        Active force Q held over the previous step (N), positive in tension.
    attachment_accel_m_per_s2 : float or numpy.ndarray
        Fuselage vertical acceleration at the gear's attachment point (m/s^2), positive
        up; NaN where no IMU sample is available.

    """

    stamp_ns: int
    stroke_m: Any
    stroke_rate_m_per_s: Any
    active_force_n: Any
    attachment_accel_m_per_s2: Any = math.nan


@runtime_checkable
class ControlLaw(Protocol):
    """What a control law implements (one gear; a bank implements the same on arrays).

    A law class is built as ``Law(params, dt_s)``, ``params`` an instance of its
    ``Params`` class attribute (a frozen :class:`~gear_hil.base.params.Params` dataclass).
    Optional: a ``default_params(gear)`` classmethod (per-gear defaults) and a
    ``bank(params_per_gear, dt_s, batch)`` classmethod (a vectorised form for batched
    offline runs); ``linear_state_space()`` returning a :class:`LinearLaw` for the
    stability check.
    """

    needs_imu: bool

    def reset(self) -> None:
        """Clear the law's state: the next update is a first sample."""

    def update(self, sample: StrutSample) -> Any:
        """Take the strut sample at t_k and return the spool command l_k (m)."""

    def terms(self) -> Mapping[str, Any]:
        """Return the law's internal terms of the last update, SI units in their names.

        Pure (asking changes nothing), the same keys at every call, before the first update
        too: the controller state's names are fixed from them (gear_control.state). Optional:
        a law without it runs the same.
        """


@dataclass(frozen=True)
class LinearLaw:
    """A law's linearisation: x_(k+1) = a x_k + b y_k, output = c x_k + d y_k.

    ``inputs`` names the measured signals of y (of :data:`MEASUREMENTS`). ``output`` is
    ``'force_demand_n'`` for a force law (the demand Q* that ``valve``, the law's valve
    model, turns into a spool command: unsaturated, the plant then makes
    Q = sign sign_hat (K / K_hat) Q*, at any operating point) or ``'spool_m'`` for a law
    that commands the spool directly (the PID).
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    inputs: tuple[str, ...]
    dt_s: float
    output: str = 'force_demand_n'
    valve: ValveModel | None = None

    def __post_init__(self) -> None:
        if self.output not in ('force_demand_n', 'spool_m'):
            raise ValueError(f"LinearLaw: output must be 'force_demand_n' or 'spool_m', "
                             f'got {self.output!r}')
        if self.output == 'force_demand_n' and not isinstance(self.valve, ValveModel):
            raise ValueError('LinearLaw: a force law needs its valve model (valve=...)')
        n, m = self.a.shape[0], len(self.inputs)
        if self.a.shape != (n, n) or self.b.shape != (n, m) or self.c.shape != (1, n) \
                or self.d.shape != (1, m):
            raise ValueError(f'LinearLaw: A {self.a.shape}, B {self.b.shape}, C {self.c.shape}'
                             f' and D {self.d.shape} do not fit {n} states and {m} inputs')
        unknown = set(self.inputs) - set(MEASUREMENTS)
        if unknown:
            raise ValueError(f'LinearLaw: unknown inputs {sorted(unknown)}; '
                             f'known: {", ".join(MEASUREMENTS)}')


@dataclass(frozen=True)
class CentralisedLinearLaw:
    """A centralised force law's linearisation: one law, three gears' signals in and out.

    ``x_(k+1) = a x_k + b y_k`` and ``Q*_k = c x_k + d y_k``, Q* the three force demands
    (nose, left main, right main), which ``valve``, the law's valve model, turns into spool
    commands. ``inputs`` names the entries of y as ``(signal, gear index)`` pairs, each
    signal one of :data:`MEASUREMENTS`.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    inputs: tuple[tuple[str, int], ...]
    dt_s: float
    valve: ValveModel
    output: str = 'force_demand_n'

    def __post_init__(self) -> None:
        if self.output != 'force_demand_n':
            raise ValueError("CentralisedLinearLaw: output must be 'force_demand_n', "
                             f'got {self.output!r}')
        if not isinstance(self.valve, ValveModel):
            raise ValueError('CentralisedLinearLaw: a force law needs its valve model')
        n, m = self.a.shape[0], len(self.inputs)
        if self.a.shape != (n, n) or self.b.shape != (n, m) or self.c.shape != (3, n) \
                or self.d.shape != (3, m):
            raise ValueError(f'CentralisedLinearLaw: A {self.a.shape}, B {self.b.shape}, '
                             f'C {self.c.shape} and D {self.d.shape} do not fit {n} states, '
                             f'{m} inputs and 3 outputs')
        unknown = {name for name, _ in self.inputs} - set(MEASUREMENTS)
        bad_gear = [g for _, g in self.inputs if g not in (0, 1, 2)]
        if unknown or bad_gear:
            raise ValueError(f'CentralisedLinearLaw: unknown inputs {sorted(unknown)} or gear '
                             f'indices {bad_gear}; known: {", ".join(MEASUREMENTS)}, 0..2')


#: The signals a law may use, by their StrutSample field names.
MEASUREMENTS = ('stroke_m', 'stroke_rate_m_per_s', 'active_force_n',
                'attachment_accel_m_per_s2')

#: K of the plant's default valve, 5.8e9 (0.6 x 0.02)^2 (20.7e6 - 0.345e6) / 850 N/m^2
#: (2.0001e10, docs/model.md): a law's model need not equal the plant's.
DEFAULT_VALVE_GAIN_N_PER_M2 = 2.0e10


@dataclass(frozen=True)
class ValveModel(Params):
    """A law's own model of the servo valve, Q = sign K l |l| (model.md section 3).

    It may differ from the plant's valve: that is how robustness to a mis-modelled valve
    is studied. The defaults are those of the plant's default valve (20 kN at 1 mm).
    """

    gain_n_per_m2: float = param(DEFAULT_VALVE_GAIN_N_PER_M2, 'K of Q = sign K l |l|',
                                 unit='N/m^2', min=0.0, min_exclusive=True)
    spool_limit_m: float = param(0.001, 'spool travel: commands clipped to [-limit, limit]',
                                 unit='m', min=0.0, min_exclusive=True)
    force_sign: float = param(-1.0, "valve porting, as the plant's force_sign",
                              choices=(-1.0, 1.0))

    @property
    def max_force_n(self) -> float:
        """Force magnitude at full spool travel, K L^2."""
        return self.gain_n_per_m2 * self.spool_limit_m ** 2

    def spool_for(self, force_n):
        """Return the unclipped spool displacement that gives ``force_n`` (N): the inverse.

        l = sign sgn(Q) sqrt(|Q| / K), elementwise (a float for a float).
        """
        return spool_for_force(force_n, self.gain_n_per_m2, self.force_sign)

    def clip(self, spool_m):
        """Clip a spool displacement to the travel limit, elementwise."""
        return clip_spool(spool_m, self.spool_limit_m)


def spool_for_force(force_n, gain_n_per_m2, force_sign):
    """Return l = sign sgn(Q) sqrt(|Q| / K), the valve law's inverse (a float for floats).

    For arrays (a bank: one gain and sign per gear) it is elementwise.
    """
    if isinstance(force_n, float) and isinstance(gain_n_per_m2, float):
        return math.copysign(math.sqrt(abs(force_n) / gain_n_per_m2), force_n) * force_sign
    f = np.asarray(force_n, dtype=float)
    return np.sign(f) * np.sqrt(np.abs(f) / gain_n_per_m2) * force_sign


def clip_spool(spool_m, limit_m):
    """Clip a spool displacement to [-limit_m, limit_m] (a float for floats)."""
    if isinstance(spool_m, float) and isinstance(limit_m, float):
        return limit_m if spool_m > limit_m else -limit_m if spool_m < -limit_m else spool_m
    return np.clip(spool_m, -limit_m, limit_m)

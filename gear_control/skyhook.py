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

"""Compensated skyhook and skyhook: force laws on the strut rate and the fuselage velocity.

Per gear, at sample k (period h; sign conventions in :mod:`gear_control.law`)::

    v_k = lam v_(k-1) + tau (1 - lam) a_k,     lam = exp(-h / tau)
    Q*_k = -rho cs_hat sdot_k + c_sky v_k - k_c s_k
    l_k = clip(sign sgn(Q*_k) sqrt(|Q*_k| / K_hat), -L, L)

- v is the attachment point's vertical velocity estimated from the IMU acceleration a by
  leaky integration: the exact discretisation of dv/dt = a - v / tau for a held over the
  step, so a constant a gives v -> tau a (no drift) and, for omega tau >> 1, v is the
  integral of a (its phase lead over the integral at the 2.2 Hz bounce mode is
  atan(1 / (omega tau)) + omega h / 2, 2.5 deg at tau = 2 s, h = 1 ms). v_(-1) = 0.
- -rho cs_hat sdot cancels the fraction rho of the strut's passive damping force cs sdot,
  as the law models it (cs_hat): on this airframe the main struts are so stiffly damped
  (cs omega is about 5 times the tyre stiffness at 2.2 Hz) that the fuselage rides on its
  tyres, and softening the strut is what lowers the bounce (docs/controllers.md).
- c_sky v is the skyhook force: a positive Q pulls the fuselage down at the attachment
  point, so Q = c_sky v opposes the fuselage's vertical motion there.
- -k_c s optionally cancels part of the strut spring.
- The force demand Q* becomes a spool command through the law's own valve model
  (:class:`~gear_control.law.ValveModel`), which may differ from the plant's.

:class:`Skyhook` is the same law with rho = 0 (no damping cancellation) by default.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Callable, Sequence

from gear_control.errors import LawError, MeasurementError
from gear_control.law import clip_spool, LinearLaw, spool_for_force, StrutSample, ValveModel
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import param, Params
import numpy as np

#: The paper's strut damping cs (Table 2, N s/m): nose gear, and each main gear.
NOSE_STRUT_DAMPING_N_S_PER_M = 1.43e5
MAIN_STRUT_DAMPING_N_S_PER_M = 6.25e5


@dataclass(frozen=True)
class CompensatedSkyhookParams(Params):
    """One gear's compensated-skyhook law (the defaults are a main gear's)."""

    damping_fraction: float = param(
        0.8, 'rho: fraction of the modelled passive strut damping force cancelled',
        min=0.0, max=1.0)
    strut_damping_n_s_per_m: float = param(
        MAIN_STRUT_DAMPING_N_S_PER_M, "cs_hat: the law's model of the strut damping cs",
        unit='N s/m', min=0.0)
    skyhook_damping_n_s_per_m: float = param(
        20000.0, "c_sky: skyhook damping on the attachment point's vertical velocity",
        unit='N s/m', min=0.0)
    spring_n_per_m: float = param(
        0.0, 'k_c: the force demand gets -k_c s (a positive k_c softens the strut spring)',
        unit='N/m')
    velocity_leak_time_constant_s: float = param(
        2.0, 'tau: leak of the velocity estimate integrated from the IMU acceleration',
        unit='s', min=0.0, min_exclusive=True, max=1000.0)
    valve: ValveModel = param(ValveModel(), "the law's model of the servo valve")


class CompensatedSkyhook:
    """Compensated-skyhook law for one gear, or a bank (see the module docstring).

    Parameters
    ----------
    params : CompensatedSkyhookParams
        The gear's parameters.
    dt_s : float
        Sample period h (s), > 0.

    """

    Params = CompensatedSkyhookParams
    #: The gains ``gear-hil tune --controller`` searches, with their bounds.
    TUNABLE = {'damping_fraction': (0.0, 0.95), 'skyhook_damping_n_s_per_m': (0.0, 1.0e5)}
    #: What may change while the law runs (gear_control.live): every gain and model value
    #: but the valve's porting (force_sign).
    LIVE = ('damping_fraction', 'strut_damping_n_s_per_m', 'skyhook_damping_n_s_per_m',
            'spring_n_per_m', 'velocity_leak_time_constant_s', 'valve.gain_n_per_m2',
            'valve.spool_limit_m')

    def __init__(self, params: CompensatedSkyhookParams, dt_s: float):
        self._setup((params,), dt_s, ())

    @classmethod
    def default_params(cls, gear: str) -> CompensatedSkyhookParams:
        """Return the defaults of ``gear``: the nose's modelled damping is the nose's cs."""
        if gear == 'nose':
            return cls.Params(strut_damping_n_s_per_m=NOSE_STRUT_DAMPING_N_S_PER_M)
        return cls.Params()

    @classmethod
    def bank(cls, params: Sequence[CompensatedSkyhookParams], dt_s: float,
             batch: int | None = None) -> CompensatedSkyhook:
        """Build a bank: one gear per entry of ``params`` (trailing axis), ``batch`` runs."""
        law = cls.__new__(cls)
        lead = () if batch is None else (int(batch),)
        law._setup(tuple(params), dt_s, lead + (len(params),))
        return law

    def _setup(self, params: tuple[CompensatedSkyhookParams, ...], dt_s: float,
               shape: tuple[int, ...]) -> None:
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) \
                or not math.isfinite(dt_s) or not dt_s > 0.0:
            raise ParameterError('dt_s', f'must be a finite number > 0, got {dt_s!r}')
        if not params or not all(isinstance(p, CompensatedSkyhookParams) for p in params):
            raise TypeError(f'params must be {CompensatedSkyhookParams.__name__}')
        self.params = params
        self.dt_s = float(dt_s)
        self.shape = shape
        self._scalar = shape == ()
        self.needs_imu = any(p.skyhook_damping_n_s_per_m != 0.0 for p in params)
        self._set_coefficients(params)
        self.reset()

    def _set_coefficients(self, params: tuple[CompensatedSkyhookParams, ...]) -> None:
        coef = []
        for p in params:
            lam = math.exp(-self.dt_s / p.velocity_leak_time_constant_s)
            coef.append((lam, p.velocity_leak_time_constant_s * (1.0 - lam),
                         p.damping_fraction * p.strut_damping_n_s_per_m,
                         p.skyhook_damping_n_s_per_m, p.spring_n_per_m,
                         p.valve.gain_n_per_m2, p.valve.spool_limit_m, p.valve.force_sign))
        self.params = params
        if self._scalar:
            self._coef = coef[0]
        else:
            (self._lam, self._gain, self._cd, self._csky, self._kc, self._k, self._lim,
             self._sign) = (np.array(c, dtype=float) for c in zip(*coef))

    def retune(self, params) -> Callable[[], None]:
        """Prepare new gains (one gear's parameters, or one per gear for a bank).

        Returns the function that commits them; the next update uses them. The velocity
        estimate v carries on (a new leak tau changes how it evolves, not its value), so
        the law continues without a bump; each force term acts with its new gain at once.
        Refused (:class:`~gear_control.errors.LawError`): a new valve porting, or a
        skyhook damping on a law started without the IMU (c_sky = 0: it reads none).
        """
        new = (params,) if isinstance(params, CompensatedSkyhookParams) else tuple(params)
        if len(new) != len(self.params) or not all(
                isinstance(p, CompensatedSkyhookParams) for p in new):
            raise TypeError(f'params must be {len(self.params)} CompensatedSkyhookParams')
        if any(p.valve.force_sign != old.valve.force_sign for p, old in zip(new, self.params)):
            raise LawError('valve.force_sign cannot change while the law runs')
        if not self.needs_imu and any(p.skyhook_damping_n_s_per_m != 0.0 for p in new):
            raise LawError('skyhook_damping_n_s_per_m: the law was started without the IMU '
                           '(skyhook damping 0); restart it with a skyhook damping to use it')
        return lambda: self._set_coefficients(new)

    def reset(self) -> None:
        """Clear the velocity estimate and the terms."""
        zero = 0.0 if self._scalar else np.zeros(self.shape)
        self._v = zero
        self._terms = {name: zero for name in TERMS}

    def update(self, sample: StrutSample) -> Any:
        """Take the strut sample at t_k, return the spool command l_k (m)."""
        if self._scalar:
            return self._update_one(sample)
        return self._update_bank(sample)

    def _update_one(self, sample: StrutSample) -> float:
        lam, gain, cd, csky, kc, k, lim, sign = self._coef
        s, sdot = float(sample.stroke_m), float(sample.stroke_rate_m_per_s)
        v = self._v
        if self.needs_imu:
            a = float(sample.attachment_accel_m_per_s2)
            if not math.isfinite(a):
                raise MeasurementError(f'attachment acceleration must be finite, got {a!r}'
                                       ' (this law needs the IMU)')
            v = lam * v + gain * a
        if not (math.isfinite(s) and math.isfinite(sdot)):
            raise MeasurementError(f'stroke and its rate must be finite, got {s!r}, {sdot!r}')
        damping, skyhook, spring = -cd * sdot, csky * v, -kc * s
        force = damping + skyhook + spring
        spool = spool_for_force(force, k, sign)
        out = clip_spool(spool, lim)
        self._v = v
        self._terms = dict(zip(TERMS, (v, damping, skyhook, spring, force, spool,
                                       float(out != spool))))
        return out

    def _update_bank(self, sample: StrutSample) -> np.ndarray:
        s = np.asarray(sample.stroke_m, dtype=float)
        sdot = np.asarray(sample.stroke_rate_m_per_s, dtype=float)
        v = self._v
        if self.needs_imu:
            a = np.asarray(sample.attachment_accel_m_per_s2, dtype=float)
            if not np.all(np.isfinite(a)):
                raise MeasurementError('attachment acceleration must be finite (this law '
                                       'needs the IMU)')
            v = self._lam * v + self._gain * a
        if s.shape != self.shape or sdot.shape != self.shape:
            raise ValueError(f'stroke and rate must have shape {self.shape}, got {s.shape} '
                             f'and {sdot.shape}')
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(sdot))):
            raise MeasurementError('stroke and its rate must be finite')
        damping, skyhook, spring = -self._cd * sdot, self._csky * v, -self._kc * s
        force = damping + skyhook + spring
        spool = spool_for_force(force, self._k, self._sign)
        out = clip_spool(spool, self._lim)
        self._v = v
        self._terms = dict(zip(TERMS, (v, damping, skyhook, spring, force, spool,
                                       (out != spool).astype(float))))
        return out

    def terms(self) -> dict[str, Any]:
        """Return the terms of the last update (velocity estimate, forces, spool, saturated)."""
        return dict(self._terms)

    def linear_state_space(self, gear: int = 0) -> LinearLaw:
        """Return the law's linearisation for one gear: state v, force demand out.

        ``x_(k+1) = lam x_k + tau (1 - lam) a_k`` with x_k = v_(k-1), and
        ``Q* = lam c_sky x_k + c_sky tau (1 - lam) a_k - rho cs_hat sdot_k - k_c s_k``.
        """
        lam, gain, cd, csky, kc, *_ = self._coef if self._scalar else (
            self._lam[gear], self._gain[gear], self._cd[gear], self._csky[gear],
            self._kc[gear])
        return LinearLaw(np.array([[lam]]), np.array([[0.0, 0.0, gain]]),
                         np.array([[csky * lam]]), np.array([[-kc, -cd, csky * gain]]),
                         ('stroke_m', 'stroke_rate_m_per_s', 'attachment_accel_m_per_s2'),
                         self.dt_s, valve=self.params[0 if self._scalar else gear].valve)


class Skyhook(CompensatedSkyhook):
    """Skyhook alone: the compensated-skyhook law with no damping cancellation (rho = 0)."""

    TUNABLE = {'skyhook_damping_n_s_per_m': (0.0, 2.0e5)}

    @classmethod
    def default_params(cls, gear: str) -> CompensatedSkyhookParams:
        """Return the defaults of ``gear``: rho = 0 and a skyhook damping of 50 kN s/m."""
        return super().default_params(gear).replace(damping_fraction=0.0,
                                                    skyhook_damping_n_s_per_m=50000.0)


#: Names of :meth:`CompensatedSkyhook.terms`, in order.
TERMS = ('velocity_estimate_m_per_s', 'damping_term_n', 'skyhook_term_n', 'spring_term_n',
         'force_demand_n', 'spool_unsaturated_m', 'saturated')

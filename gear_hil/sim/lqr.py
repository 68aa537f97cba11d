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

"""lqr: one centralised LQG law for the three gears, designed from the airframe model.

The law's design model is the default airframe (``gear_sim.PlantParams()``, Table 2),
discretised exactly (ZOH) at the run's step h, in relative coordinates
e = [s, d, q_dot]: the strut deflections s = G q, the tyre deflections d_i = u_i - ug_i
and the six velocities. A runway elevation held over a step leaves the airframe at rest on
it, so e is driven by the active forces and the runway *rate* only (exactly, for the
plant's held inputs; ug_dot_k = (ug_(k+1) - ug_k) / h)::

    e_(k+1) = A e_k + B Q_k + W ug_dot_k
    Q_k     = (1 - mu) Q*_k + mu z_k,      z_(k+1) = lam z_k + (1 - lam) Q*_k

z is the valve lag in the force domain (the assumed time constant tau_hat: lam =
exp(-h / tau_hat), mu = tau_hat / h (1 - lam), the plant's step-mean spool; no z when
tau_hat = 0, Q_k = Q*_k). The control is the three force demands Q* (sign conventions of
:mod:`gear_control.law`: Q positive in strut tension).

LQR: Q*_k = -K [e_k, z_k] / m, K from the discrete Riccati equation for the cost
sum_k |C_c [e_k, z_k] + D_c Q*_k|^2 on the fuselage's bounce, pitch and roll
accelerations at t_k (linear in the state and the held force: cross terms N), the three
strut travels and the three forces, each divided by its Bryson scale; m >= 1 is a gain
margin (the optimum is m = 1; m > 1 keeps the loop stable with a stronger valve).

Estimator (steady-state Kalman filter, current form), from the measured signals of the
three gears, s and s_dot (and, with ``use_imu``, the attachment accelerations), driven by
the *measured* force Q_(k-1) held over the previous step::

    e-_k = A e_(k-1) + B Q_(k-1)
    e_k  = e-_k + L (y_k - C e-_k - D Q_(k-1))

L from the filter's Riccati equation with the runway rate as white process noise (the law's
OU model of the runway: variance 2 sigma^2 (1 - exp(-alpha V h)) / h^2) and the law's
assumed sensor noise. y also holds a pseudo-measurement, 0, of the attachment points'
vertical velocities: the absolute vertical velocity is barely observable from the struts
(an aircraft riding a long runway wave moves no strut), and this prior is its leak (as the
skyhook's velocity estimate leaks). The lag state is reconstructed from the measured force
and the demand the law sent (exact in the linear model): z_(k-1) = (Q_(k-1) - (1 - mu)
Q*_(k-1)) / mu, z_k = lam z_(k-1) + (1 - lam) Q*_(k-1), Q*_(k-1) clipped to +/- K_hat L^2.

Q*_k becomes the spool commands through the law's valve model: l = clip(sign sgn(Q*)
sqrt(|Q*| / K_hat), -L, L). In the noiseless model the attachment accelerations are a
linear function of s, s_dot and Q (the fuselage moves only under the strut forces): the IMU
adds information only through the assumed sensor noise (a test checks the identity).
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math
from typing import Any, Callable

from gear_control.errors import LawError, MeasurementError
from gear_control.law import CentralisedLinearLaw, StrutSample, ValveModel
from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import param, Params
from gear_sim import discretise, geometry_matrix, PlantParams, state_space
from gear_sim.model import N_DOF, N_STATE
from gear_sim.plant import output_matrix
import numpy as np
from scipy.linalg import solve_discrete_are

#: Estimator state e = [s, d, q_dot]: strut and tyre deflections, the six velocities.
N_EST = N_STATE
#: Columns of the plant's sample row [x, w] that hold the active force Q.
_FORCE = slice(N_STATE + 6, N_STATE + 9)


@dataclass(frozen=True)
class LqrParams(Params):
    """The centralised LQG law: cost scales, the law's valve and runway models, its sensors.

    One set for the three gears (the law is centralised). Each cost scale is a Bryson
    scale: the signal costs (value / scale)^2 per sample, so a smaller scale weighs more.
    """

    bounce_accel_scale_m_per_s2: float = param(
        1.0, 'Bryson scale of the bounce acceleration in the cost', unit='m/s^2',
        min=0.0, min_exclusive=True)
    pitch_accel_scale_rad_per_s2: float = param(
        0.5, 'Bryson scale of the pitch acceleration in the cost', unit='rad/s^2',
        min=0.0, min_exclusive=True)
    roll_accel_scale_rad_per_s2: float = param(
        0.7, 'Bryson scale of the roll acceleration in the cost', unit='rad/s^2',
        min=0.0, min_exclusive=True)
    travel_scale_m: float = param(
        0.1, 'Bryson scale of each strut travel s in the cost', unit='m',
        min=0.0, min_exclusive=True)
    force_scale_fraction: float = param(
        20.0, "Bryson scale of each active force, as a fraction of the valve model's "
        'maximum force K_hat L^2', min=0.0, min_exclusive=True)
    gain_margin: float = param(
        1.2, 'm: the law sends Q* / m, so that a valve up to about m times stronger than '
        'modelled still cancels no more than the design (robustness, not optimality)',
        min=1.0, max=10.0)
    valve: ValveModel = param(ValveModel(), "the law's model of the servo valve")
    valve_time_constant_s: float = param(
        0.0, 'tau_hat: the valve lag the design includes (0: an ideal valve)', unit='s',
        min=0.0, max=1.0)
    use_imu: bool = param(
        False, 'the estimator also uses the attachment accelerations (the airframe IMU)')
    stroke_noise_m: float = param(
        1.0e-5, 'assumed sensor noise (standard deviation) of each strut deflection',
        unit='m', min=0.0, min_exclusive=True)
    stroke_rate_noise_m_per_s: float = param(
        1.0e-3, 'assumed sensor noise (standard deviation) of each strut rate',
        unit='m/s', min=0.0, min_exclusive=True)
    accel_noise_m_per_s2: float = param(
        0.01, 'assumed sensor noise (standard deviation) of each attachment acceleration',
        unit='m/s^2', min=0.0, min_exclusive=True)
    velocity_prior_m_per_s: float = param(
        0.001, 'standard deviation of the zero pseudo-measurement of each attachment '
        "point's vertical velocity (the leak of the absolute-velocity estimate)",
        unit='m/s', min=0.0, min_exclusive=True)
    runway_sigma_m: float = param(
        0.016, "sigma of the law's runway model (grade D of Table 1)", unit='m',
        min=0.0, min_exclusive=True)
    runway_bandwidth_rad_per_s: float = param(
        2.286, "alpha V of the law's runway model (0.127 rad/m at 18 m/s)", unit='rad/s',
        min=0.0, min_exclusive=True)


@dataclass(frozen=True)
class LqrDesign:
    """The law's design at one step: its model, the LQR gain and the Kalman gain.

    ``a_est``, ``b_est`` (held force), ``w_est`` (runway rate) are the estimator's model
    of e = [s, d, q_dot]; ``c_meas``, ``d_meas`` its measurements (the last three rows the
    velocity pseudo-measurement); ``kalman`` L. ``a``,
    ``b`` are the LQR's model of [e, z] and ``gain`` K (Q* = -K [e, z]). ``lag`` and
    ``mean_weight`` are lam and mu (0 without a lag).
    """

    dt_s: float
    a_est: np.ndarray
    b_est: np.ndarray
    w_est: np.ndarray
    c_meas: np.ndarray
    d_meas: np.ndarray
    kalman: np.ndarray
    a: np.ndarray
    b: np.ndarray
    gain: np.ndarray
    lag: float
    mean_weight: float
    measurements: tuple[str, ...]

    @property
    def lagged(self) -> bool:
        """Whether the design includes the valve lag state z."""
        return self.a.shape[0] > N_EST

    def regulator_poles(self) -> np.ndarray:
        """Return the LQR closed loop's eigenvalues, eig(A - B K) on [e, z]."""
        return np.linalg.eigvals(self.a - self.b @ self.gain)

    def estimator_poles(self) -> np.ndarray:
        """Return the estimator error's eigenvalues, eig((I - L C) A)."""
        return np.linalg.eigvals((np.eye(N_EST) - self.kalman @ self.c_meas) @ self.a_est)


def relative_coordinates(plant: PlantParams) -> tuple[np.ndarray, np.ndarray]:
    """Return (S, J) with e = S x - J ug: x = [q, q_dot] to e = [s, d, q_dot].

    s = G q are the strut deflections and d_i = u_i - ug_i the tyre deflections (positive
    as the tyre extends); the airframe's forces depend on q only through them.
    """
    g = geometry_matrix(plant.airframe)
    t = np.vstack([g, np.eye(3, N_DOF, 3)])  # [s; u_i] = T q
    s = np.eye(N_STATE)
    s[:N_DOF, :N_DOF] = t
    j = np.zeros((N_STATE, 3))
    j[3:6] = np.eye(3)
    return s, j


@functools.lru_cache(maxsize=32)
def design(params: LqrParams, dt_s: float) -> LqrDesign:
    """Design the law at step ``dt_s`` (s): the LQR and Kalman gains (cached)."""
    plant = PlantParams()
    af = plant.airframe
    dm = discretise(state_space(af), dt_s)
    # The exact ZOH model in relative coordinates: the runway elevation held over a step
    # leaves the airframe at rest on it (Ad x_J + Bd_ug ug = x_J), so only the runway
    # rate ug_dot = (ug_(k+1) - ug_k) / h drives e.
    s_mat, j_mat = relative_coordinates(plant)
    s_inv = np.linalg.inv(s_mat)
    a_est = s_mat @ dm.ad @ s_inv
    b_est = s_mat @ dm.bd[:, 6:9]
    w_est = s_mat @ dm.bd[:, 3:6] - dt_s * j_mat
    phi = math.exp(-params.runway_bandwidth_rad_per_s * dt_s)
    eye = np.eye(3)
    # The LQR's model: [e, z] with the force-domain valve lag.
    tau = params.valve_time_constant_s
    lag = math.exp(-dt_s / tau) if tau > 0.0 else 0.0
    mu = tau / dt_s * (1.0 - lag) if tau > 0.0 else 0.0
    n = N_EST + (3 if tau > 0.0 else 0)
    a = np.zeros((n, n))
    a[:N_EST, :N_EST] = a_est
    force_x = np.zeros((3, n))  # Q_k = force_x [e, z] + force_u Q*_k
    force_u = (1.0 - mu) * eye
    if tau > 0.0:
        a[:N_EST, N_EST:] = mu * b_est
        a[N_EST:, N_EST:] = lag * eye
        b = np.vstack([(1.0 - mu) * b_est, (1.0 - lag) * eye])
        force_x[:, N_EST:] = mu * eye
    else:
        b = b_est
    # Cost outputs: fuselage accelerations (state and held force), travels, forces.
    y = output_matrix(plant)
    g = geometry_matrix(af)
    acc_x = np.zeros((3, n))
    acc_x[:, :N_STATE] = y[12:15, :N_STATE] @ s_inv
    acc_q = y[12:15, _FORCE]
    travel = np.zeros((3, n))
    travel[:, :3] = eye
    fmax = params.force_scale_fraction * params.valve.max_force_n
    scales = np.array([params.bounce_accel_scale_m_per_s2, params.pitch_accel_scale_rad_per_s2,
                       params.roll_accel_scale_rad_per_s2])
    cz = np.vstack([(acc_x + acc_q @ force_x) / scales[:, None],
                    travel / params.travel_scale_m, force_x / fmax])
    dz = np.vstack([acc_q @ force_u / scales[:, None], np.zeros((3, 3)), force_u / fmax])
    q_cost, r_cost, n_cost = cz.T @ cz, dz.T @ dz, cz.T @ dz
    p = solve_discrete_are(a, b, q_cost, r_cost, s=n_cost)
    gain = np.linalg.solve(r_cost + b.T @ p @ b, b.T @ p @ a + n_cost.T)
    # The steady-state Kalman filter on e from s, s_dot (and the attachment accelerations).
    names = ['stroke_m', 'stroke_rate_m_per_s']
    c_meas = [np.eye(3, N_EST), np.hstack([np.zeros((3, N_DOF)), g])]
    d_meas = [np.zeros((3, 3)), np.zeros((3, 3))]
    noise = [params.stroke_noise_m, params.stroke_rate_noise_m_per_s]
    if params.use_imu:
        attach = g[:, :3] @ y[12:15]
        names.append('attachment_accel_m_per_s2')
        c_meas.append(attach[:, :N_STATE] @ s_inv)
        d_meas.append(attach[:, _FORCE])
        noise.append(params.accel_noise_m_per_s2)
    # The pseudo-measurement v = 0 of the attachment points' vertical velocities: the
    # aircraft's mean vertical velocity is zero (what bounds the absolute-velocity drift).
    c_meas.append(np.hstack([np.zeros((3, N_DOF)), g[:, :3], np.zeros((3, 3))]))
    d_meas.append(np.zeros((3, 3)))
    noise.append(params.velocity_prior_m_per_s)
    c_meas, d_meas = np.vstack(c_meas), np.vstack(d_meas)
    r_meas = np.diag(np.repeat(np.square(noise), 3))
    # The OU track's rate over a step, (ug_(k+1) - ug_k) / h: variance 2 sigma^2 (1 - phi)
    # / h^2, white to within its mean-reverting part (a fraction (1 - phi) / 2 of it).
    rate_var = 2.0 * params.runway_sigma_m ** 2 * (1.0 - phi) / dt_s ** 2
    w_cov = rate_var * (w_est @ w_est.T)
    prior = solve_discrete_are(a_est.T, c_meas.T, w_cov, r_meas)
    kalman = np.linalg.solve(c_meas @ prior @ c_meas.T + r_meas, c_meas @ prior).T
    return LqrDesign(float(dt_s), a_est, b_est, w_est, c_meas, d_meas, kalman, a, b, gain,
                     lag, mu, tuple(names))


class Lqr:
    """The centralised LQG law: one object, the three gears' samples in, three spools out.

    Parameters
    ----------
    params : LqrParams
        The law's parameters (one set for the three gears).
    dt_s : float
        Sample period h (s), > 0: the design's step.
    batch : int, optional
        Number of runs stepped together (a leading axis on every array); None: one run,
        arrays of shape (3,).

    """

    Params = LqrParams
    #: One law for the three gears: built as ``Lqr(params, dt_s, batch)``, never per gear.
    centralised = True
    #: What ``gear-hil tune --controller lqr`` searches: the cost's Bryson scales of pitch,
    #: roll, strut travel and force, relative to the bounce acceleration's.
    TUNABLE = {'pitch_accel_scale_rad_per_s2': (0.05, 5.0),
               'roll_accel_scale_rad_per_s2': (0.05, 5.0),
               'travel_scale_m': (0.01, 1.0), 'force_scale_fraction': (0.5, 50.0)}
    #: What may change while the law runs (gear_control.live): the gain margin alone. Every
    #: other parameter is part of the design (the Riccati solutions, 3 to 6 ms each), so a
    #: new weight is a new design: set it before the run (``gear-hil tune`` offline).
    LIVE = ('gain_margin',)

    def __init__(self, params: LqrParams, dt_s: float, batch: int | None = None):
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) \
                or not math.isfinite(dt_s) or not dt_s > 0.0:
            raise ParameterError('dt_s', f'must be a finite number > 0, got {dt_s!r}')
        if not isinstance(params, LqrParams):
            raise TypeError(f'params must be {LqrParams.__name__}, got {type(params).__name__}')
        self.params = params
        self.dt_s = float(dt_s)
        self.shape = (() if batch is None else (int(batch),)) + (len(GEARS),)
        self.needs_imu = bool(params.use_imu)
        self.design = d = design(params, self.dt_s)
        self._a_t, self._b_t = d.a_est.T.copy(), d.b_est.T.copy()
        self._c_t, self._d_t, self._l_t = d.c_meas.T.copy(), d.d_meas.T.copy(), d.kalman.T.copy()
        self._kx_t = d.gain[:, :N_EST].T.copy()
        self._kz_t = d.gain[:, N_EST:].T.copy() if d.lagged else None
        self._fmax = params.valve.max_force_n
        # Fuselage vertical velocity at the attachment points, from the estimated state.
        self._attach_v_t = geometry_matrix(PlantParams().airframe)[:, :3].T
        self.reset()

    def retune(self, params: LqrParams) -> Callable[[], None]:
        """Prepare a new gain margin; return the function that commits it.

        The estimate and the force sent carry on: the next demand is the same design's,
        divided by the new m. Any other change is a new design and is refused (LawError).
        """
        if not isinstance(params, LqrParams):
            raise TypeError(f'params must be {LqrParams.__name__}, got {type(params).__name__}')
        if params.replace(gain_margin=self.params.gain_margin) != self.params:
            raise LawError('only gain_margin can change while the lqr runs: any other '
                           'parameter is a new design (set it before the run)')

        def commit() -> None:
            self.params = params
        return commit

    @classmethod
    def bank(cls, params: LqrParams, dt_s: float, batch: int | None = None) -> Lqr:
        """Return the law for ``batch`` runs (the class itself is vectorised)."""
        return cls(params, dt_s, batch)

    def reset(self) -> None:
        """Start again from static equilibrium: zero estimate, no force sent."""
        lead = self.shape[:-1]
        self._zero = np.zeros(self.shape)
        self._e = np.zeros(lead + (N_EST,))
        self._sent = np.zeros(self.shape)
        zero = np.zeros(self.shape)
        self._terms = {name: zero for name in TERMS}

    def _signal(self, sample: StrutSample, name: str) -> np.ndarray:
        value = np.asarray(getattr(sample, name), dtype=float)
        if value.shape != self.shape:
            value = np.broadcast_to(value, self.shape) if value.ndim == 0 else value
        if value.shape != self.shape:
            raise ValueError(f'{name} must have shape {self.shape}, got {value.shape}')
        if not np.all(np.isfinite(value)):
            raise MeasurementError(f'{name} must be finite' + (
                ' (this law uses the IMU)' if name == 'attachment_accel_m_per_s2' else ''))
        return value

    def update(self, sample: StrutSample) -> np.ndarray:
        """Take the three gears' samples at t_k, return the three spool commands l_k (m)."""
        d = self.design
        s = self._signal(sample, 'stroke_m')
        s_dot = self._signal(sample, 'stroke_rate_m_per_s')
        held = self._signal(sample, 'active_force_n')
        meas = [s, s_dot]
        if self.needs_imu:
            meas.append(self._signal(sample, 'attachment_accel_m_per_s2'))
        prior = self._e @ self._a_t + held @ self._b_t
        meas.append(self._zero)  # the velocity pseudo-measurement
        innovation = np.concatenate(meas, axis=-1) - prior @ self._c_t - held @ self._d_t
        e = prior + innovation @ self._l_t
        demand = -(e @ self._kx_t)
        if self._kz_t is not None:
            z_prev = (held - (1.0 - d.mean_weight) * self._sent) / d.mean_weight
            z = d.lag * z_prev + (1.0 - d.lag) * self._sent
            demand -= z @ self._kz_t
        else:
            z = held
        demand /= self.params.gain_margin
        valve = self.params.valve
        spool = valve.spool_for(demand)
        out = valve.clip(spool)
        self._e = e
        self._sent = np.clip(demand, -self._fmax, self._fmax)
        self._terms = dict(zip(TERMS, (
            demand, spool, (out != spool).astype(float), z, e[..., 0:3], e[..., 3:6],
            e[..., N_DOF:N_DOF + 3] @ self._attach_v_t, e[..., N_DOF + 3:N_STATE])))
        return out

    def terms(self) -> dict[str, Any]:
        """Return the terms of the last update, each of the law's shape (..., 3)."""
        return dict(self._terms)

    def linear_state_space(self) -> CentralisedLinearLaw:
        """Return the law's linearisation (unsaturated): state [e_(k-1), Q*_(k-1)].

        Q*_(k-1) is a state only with a lag in the design. y is [s, s_dot, Q_(k-1)] of the
        three gears, then the attachment accelerations with ``use_imu``.
        """
        d = self.design
        n_e = N_EST
        n = n_e + (3 if d.lagged else 0)
        names = ['stroke_m', 'stroke_rate_m_per_s', 'active_force_n']
        if self.needs_imu:
            names.append('attachment_accel_m_per_s2')
        m = 3 * len(names)
        meas_cols = np.r_[0:6, 9:m]  # y columns the filter measures (all but Q)
        force_cols = slice(6, 9)
        correct = np.eye(n_e) - d.kalman @ d.c_meas
        fx, gx = np.zeros((n_e, n)), np.zeros((n_e, m))
        fx[:, :n_e] = correct @ d.a_est
        gx[:, meas_cols] = d.kalman[:, :meas_cols.size]  # the pseudo-measurement is 0
        gx[:, force_cols] = correct @ d.b_est - d.kalman @ d.d_meas
        inv_m = 1.0 / self.params.gain_margin
        c = -inv_m * d.gain[:, :n_e] @ fx
        dd = -inv_m * d.gain[:, :n_e] @ gx
        if d.lagged:
            lam, mu = d.lag, d.mean_weight
            fz, gz = np.zeros((3, n)), np.zeros((3, m))
            fz[:, n_e:] = ((1.0 - lam) - lam * (1.0 - mu) / mu) * np.eye(3)
            gz[:, force_cols] = lam / mu * np.eye(3)
            kz = inv_m * d.gain[:, n_e:]
            c = c - kz @ fz
            dd = dd - kz @ gz
            a, b = np.vstack([fx, c]), np.vstack([gx, dd])
        else:
            a, b = fx, gx
        inputs = tuple((name, i) for name in names for i in range(3))
        return CentralisedLinearLaw(a, b, c, dd, inputs, self.dt_s, self.params.valve)


#: Names of :meth:`Lqr.terms`, in order; each is per gear (..., 3).
TERMS = ('force_demand_n', 'spool_unsaturated_m', 'saturated', 'lagged_force_n',
         'stroke_estimate_m', 'tyre_deflection_estimate_m',
         'attachment_velocity_estimate_m_per_s', 'unsprung_velocity_estimate_m_per_s')

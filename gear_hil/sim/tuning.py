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

"""Ziegler-Nichols ultimate-gain tuning of the three gear controllers, on the model.

The paper (spec section 3) tuned each PID by the ultimate-gain method: ki = kd = 0, kp
raised until the strut deflection oscillates without decaying or growing, giving the
ultimate gain kcr and period Tcr, then the ZN rules (:func:`zn_table`). This module runs
that experiment per gear, two ways:

* **simulation** (what the paper did, as a test engineer would on the rig): the real
  plant step (:class:`~gear_sim.AirframePlant`), the gear's own :class:`DiscretePid`
  with ki = kd = 0 and its configured travel limit, the *other two gears passive*
  (valves held at neutral, Q = 0), no runway. Excitation: the tuned gear's wheel is
  displaced so that its strut starts extended by s0 = A / kp, i.e. the first spool
  command is the stated spool amplitude A at every trial gain. The valve force
  Q = sign K l |l| has a loop gain proportional to the spool amplitude, so the kick is
  fixed in valve terms; a random runway would make the growth measurement statistical
  and drive the valve at amplitudes we do not control. kp is raised by a constant factor
  until the response is sustained, then bisected (:func:`search_ultimate_gain`).
  *Sustained* is measured (:func:`measure_oscillation`): after a settling time the strut
  deflection is high-passed (removing the slow airframe modes the kick also excites),
  cut into cycles at its zero crossings, and the geometric-mean ratio of successive cycle
  peaks over the last N cycles must be at least 1 - tol, with the oscillation above a
  floor. Tcr is the mean spacing of those crossings.
* **linear** (the cross-check): the valve replaced by its describing function at the
  stated spool amplitude, N(A) = 8 K A / (3 pi) below the travel limit
  (:func:`describing_function_n_per_m`, saturation included above it), and the
  discrete closed loop of :func:`gear_hil.sim.stability.closed_loop_matrix` (plant, valve lag
  and delay) with a P controller. Only the product kp N(A) matters, so the search is over
  the loop stiffness kappa = kp N(A) (N/m): kappa_cr is where the largest eigenvalue
  modulus crosses 1, kcr = kappa_cr / N(A), Tcr = 2 pi dt / |arg lambda| of the crossing
  eigenvalue. (With a valve lag the square law sees the lagged spool, of amplitude
  |H(w_cr)| A, and kcr = kappa_cr / (|H| N(A)); :func:`valve_amplitude_gain`.)

Because the valve hardens with amplitude, kcr is not a number of the loop alone: it falls
as 1/A. The amplitude-free quantity is the critical loop stiffness kappa_cr, reported for
both methods (for the simulation, kcr times N of the measured spool amplitude).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Callable, Generic, TypeVar

from gear_control import ControllerParams, DiscretePid, PidGains, PidParams
from gear_control.params import MAIN_GAINS, NOSE_GAINS
from gear_hil.base.errors import GearHilError, ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import param, Params
from gear_hil.sim.stability import closed_loop_matrix
from gear_sim import AirframePlant, PlantParams
from gear_sim.model import N_STATE
import numpy as np
from scipy import signal

T = TypeVar('T')

#: The paper's gains per gear (gear_control.params), for the side-by-side comparison.
PAPER_GAINS = {'nose': NOSE_GAINS, 'left_main': MAIN_GAINS, 'right_main': MAIN_GAINS}

#: Classic Ziegler-Nichols ultimate-gain rules: rule -> (kp / kcr, Ti / Tcr, Td / Tcr).
ZN_RULES = {'p': (0.5, math.inf, 0.0), 'pi': (0.45, 1.0 / 1.2, 0.0), 'pid': (0.6, 0.5, 0.125)}


class TuningError(GearHilError, ArithmeticError):
    """No ultimate gain in the searched range, or the loop diverges without oscillating."""


@dataclass(frozen=True)
class TuningParams(Params):
    """The ultimate-gain experiment: amplitude, kp search, oscillation test."""

    spool_amplitude_fraction: float = param(
        1.0, 'stated spool amplitude A as a fraction of the travel limit: the first spool '
        'command of the simulated test, and the describing-function amplitude of the '
        'linear prediction', min=0.0, min_exclusive=True, max=1.0)
    kp_min: float = param(0.1, 'first trial gain (m spool per m strut)', unit='m/m',
                          min=0.0, min_exclusive=True)
    kp_max: float = param(1e5, 'give up above this gain', unit='m/m', min=0.0,
                          min_exclusive=True)
    bracket_factor: float = param(2.0, 'kp is multiplied by this until the response is '
                                  'sustained (bracketing)', min=1.0, min_exclusive=True)
    kp_rel_tol: float = param(0.01, 'bisection stops when hi / lo - 1 is below this',
                              min=1e-9, max=1.0)
    duration_s: float = param(0.6, 'simulated time of one trial', unit='s', min=0.0,
                              min_exclusive=True)
    settle_s: float = param(0.2, 'initial time left out of the oscillation test', unit='s',
                            min=0.0)
    n_cycles: int = param(10, 'cycles whose peaks are compared (the last ones of the trial)',
                          min=2)
    ratio_tol: float = param(0.01, 'sustained: geometric-mean ratio of successive cycle '
                             'peaks >= 1 - ratio_tol', min=0.0, max=0.5)
    floor_fraction: float = param(0.01, 'sustained oscillations must keep a spool amplitude '
                                  'above this fraction of A', min=0.0, max=1.0)
    highpass_hz: float = param(10.0, 'corner of the 4th-order Butterworth high-pass that '
                               'removes the slow airframe modes before the test (0: none)',
                               unit='Hz', min=0.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.kp_min < self.kp_max:
            raise ParameterError('kp_max', f'must be above kp_min ({self.kp_min:g}), '
                                 f'got {self.kp_max:g}')
        if not self.settle_s < self.duration_s:
            raise ParameterError('settle_s', f'must be below duration_s ({self.duration_s:g} '
                                 f's), got {self.settle_s:g}')


@dataclass(frozen=True)
class TuneConfig(Params):
    """Everything ``gear-hil tune`` needs: the model, the controllers, dt, the experiment."""

    plant: PlantParams = param(PlantParams(), 'airframe and actuator')
    controller: ControllerParams = param(ControllerParams(), 'one PID per gear (travel '
                                         'limit and filter are used; gains replaced)')
    tuning: TuningParams = param(TuningParams(), 'the ultimate-gain experiment')
    dt_s: float = param(0.001, 'plant step and controller sample period', unit='s',
                        min=1e-6, max=0.1)

    def __post_init__(self) -> None:
        super().__post_init__()
        hp = self.tuning.highpass_hz
        if not hp < 0.5 / self.dt_s:
            raise ParameterError('tuning.highpass_hz', f'must be below the Nyquist frequency '
                                 f'{0.5 / self.dt_s:g} Hz, got {hp:g}')


# ---------------------------------------------------------------- Ziegler-Nichols rules


@dataclass(frozen=True)
class ZnTable:
    """The Ziegler-Nichols ultimate-gain table for one (kcr, Tcr)."""

    p: PidGains
    pi: PidGains
    pid: PidGains

    def to_dict(self) -> dict:
        """Return ``{'p': {...}, 'pi': {...}, 'pid': {...}}`` of gains."""
        return {rule: getattr(self, rule).to_dict() for rule in ZN_RULES}


def zn_table(kcr: float, tcr_s: float) -> ZnTable:
    """Apply the classic ZN rules: ki = kp / Ti, kd = kp Td.

    P: kp = 0.5 kcr; PI: kp = 0.45 kcr, Ti = Tcr / 1.2; PID: kp = 0.6 kcr, Ti = Tcr / 2,
    Td = Tcr / 8.
    """
    if not (math.isfinite(kcr) and kcr > 0.0 and math.isfinite(tcr_s) and tcr_s > 0.0):
        raise ValueError(f'kcr and tcr_s must be finite and > 0, got {kcr!r}, {tcr_s!r}')
    rows = {}
    for rule, (kp_f, ti_f, td_f) in ZN_RULES.items():
        kp = kp_f * kcr
        rows[rule] = PidGains(kp, kp / (ti_f * tcr_s), kp * td_f * tcr_s)
    return ZnTable(**rows)


@dataclass(frozen=True)
class PaperImplied:
    """What a PID's gains imply if they came from the classic ZN PID rule.

    ``kcr = kp / 0.6``; Tcr from Ti = kp / ki (Tcr = 2 Ti) and, independently, from
    Td = kd / kp (Tcr = 8 Td). A ZN-tuned PID has the two equal (Ti = 4 Td).
    """

    kcr: float
    tcr_from_ki_s: float
    tcr_from_kd_s: float

    def to_dict(self) -> dict:
        """Return the fields as a dict."""
        return {'kcr': self.kcr, 'tcr_from_ki_s': self.tcr_from_ki_s,
                'tcr_from_kd_s': self.tcr_from_kd_s}


def zn_implied(gains: PidGains) -> PaperImplied:
    """Invert the ZN PID rule for ``gains`` (inf where a gain is zero)."""
    kp, ki, kd = gains.kp, gains.ki_per_s, gains.kd_s
    return PaperImplied(kp / 0.6, 2.0 * kp / ki if ki > 0.0 else math.inf,
                        8.0 * kd / kp if kp > 0.0 else math.inf)


# ---------------------------------------------------------------- the valve


def describing_function_n_per_m(force_per_spool_squared_n_per_m2: float, limit_m: float,
                                amplitude_m) -> np.ndarray:
    """Equivalent gain N(a) (N/m) of Q = K sat(l) |sat(l)| for l = a sin(wt).

    Below the travel limit L, N = 8 K a / (3 pi) (the fundamental of sin|sin| is
    8 / (3 pi)); above it, with c = sqrt(1 - (L/a)^2),
    N = 4 K / (pi a) [a^2 (2/3 - c + c^3 / 3) + L^2 c], which peaks at 1.022 times
    N(L) near a = 1.075 L and then falls like 1/a.
    """
    k, lim = float(force_per_spool_squared_n_per_m2), float(limit_m)
    a = np.asarray(amplitude_m, float)
    if not (k > 0.0 and lim > 0.0) or np.any(~(a > 0.0)) or not np.all(np.isfinite(a)):
        raise ValueError('K, the limit and the amplitude must be finite and > 0')
    c = np.sqrt(np.clip(1.0 - (lim / np.maximum(a, lim)) ** 2, 0.0, 1.0))
    sat = 4.0 * k / (math.pi * a) * (a ** 2 * (2.0 / 3.0 - c + c ** 3 / 3.0) + lim ** 2 * c)
    return np.where(a <= lim, 8.0 * k * a / (3.0 * math.pi), sat)


def valve_amplitude_gain(plant: PlantParams, dt_s: float, omega_rad_per_s: float) -> float:
    """Return |H|: step-mean spool amplitude per command amplitude at frequency omega.

    The valve lag of :class:`~gear_sim.ServoValve` (exact over each step, the force from
    the step-mean spool) is linear: spool_(k+1) = g spool_k + (1 - g) c_k and
    mean_k = c_k + m (spool_k - c_k), g = exp(-dt/tau), m = tau/dt (1 - g). The transport
    delay does not change the amplitude. 1 for an ideal valve.
    """
    tau = plant.actuator.valve_time_constant_s
    if tau <= 0.0:
        return 1.0
    g = math.exp(-dt_s / tau)
    m = tau / dt_s * (1.0 - g)
    z = complex(math.cos(omega_rad_per_s * dt_s), math.sin(omega_rad_per_s * dt_s))
    return abs((1.0 - m) + m * (1.0 - g) / (z - g))


def _travel_m(plant: PlantParams, pid: PidParams) -> float:
    """Spool travel the loop can use: the controller clip or the valve stop, if smaller."""
    return min(pid.output_limit_m, plant.actuator.spool_limit_m)


# ---------------------------------------------------------------- the oscillation test


@dataclass(frozen=True)
class Oscillation:
    """The last N cycles of one trial's response.

    ``status`` is ``'none'`` (fewer than N cycles), ``'decaying'``, ``'sustained'`` or
    ``'growing'``; :attr:`at_or_above_critical` is what the kp search uses.
    """

    status: str
    ratio_per_cycle: float
    period_s: float
    amplitude: float
    cycles: int

    @property
    def at_or_above_critical(self) -> bool:
        """True for a sustained or growing oscillation."""
        return self.status in ('sustained', 'growing')


def measure_oscillation(record, dt_s: float, params: TuningParams,
                        floor: float = 0.0) -> Oscillation:
    """Test one response for a sustained oscillation (the ZN criterion).

    Parameters
    ----------
    record : array_like
        The measured output (here the strut deflection, m), one sample per step.
    dt_s : float
        Sample period, s.
    params : TuningParams
        High-pass corner, settling time, N cycles and the ratio tolerance.
    floor : float, optional
        The last cycle's peak must exceed it (record units), so that a response that has
        decayed into round-off is not taken for a sustained one.

    Returns
    -------
    Oscillation
        Per-cycle peak ratio (geometric mean over the last N cycles), the period (mean
        crossing spacing, linearly interpolated), the mean peak, the status.

    """
    y = np.asarray(record, float)
    if y.ndim != 1 or y.size < 4:
        raise ValueError(f'record must be 1-D with at least 4 samples, got shape {y.shape}')
    if not (dt_s > 0.0 and math.isfinite(dt_s)):
        raise ValueError(f'dt_s must be finite and > 0, got {dt_s!r}')
    if params.highpass_hz > 0.0:
        if not params.highpass_hz < 0.5 / dt_s:
            raise ValueError(f'highpass_hz {params.highpass_hz:g} is not below the Nyquist '
                             f'frequency {0.5 / dt_s:g} Hz')
        sos = signal.butter(4, params.highpass_hz, 'highpass', fs=1.0 / dt_s, output='sos')
        # Started as if the first sample had always been there: only changes pass.
        y, _ = signal.sosfilt(sos, y, zi=signal.sosfilt_zi(sos) * y[0])
    y = y[int(round(params.settle_s / dt_s)):]
    n = params.n_cycles
    neg = np.signbit(y)
    idx = np.flatnonzero(neg[1:] != neg[:-1])
    if not np.all(np.isfinite(y)):
        return Oscillation('growing', math.inf, math.nan, math.inf, 0)   # diverged
    if idx.size < 2 * n + 1:
        return Oscillation('none', 0.0, math.nan, 0.0, int(idx.size // 2))
    idx = idx[-(2 * n + 1):]
    t = idx + y[idx] / (y[idx] - y[idx + 1])           # fractional crossing index
    peaks = np.array([np.abs(y[idx[2 * j] + 1:idx[2 * j + 2] + 1]).max() for j in range(n)])
    if peaks[0] > 0.0:
        ratio = float((peaks[-1] / peaks[0]) ** (1.0 / (n - 1)))
    else:
        ratio = math.inf
    period = float((t[-1] - t[0]) / n * dt_s)
    if peaks[-1] <= floor or ratio < 1.0 - params.ratio_tol:
        status = 'decaying'
    elif ratio > 1.0 + params.ratio_tol:
        status = 'growing'
    else:
        status = 'sustained'
    return Oscillation(status, ratio, period, float(peaks.mean()), n)


# ---------------------------------------------------------------- the kp search


@dataclass(frozen=True)
class Search(Generic[T]):
    """Outcome of :func:`search_ultimate_gain`: lo is below critical, hi at or above."""

    lo: float
    hi: float
    at_hi: T
    trials: int


def search_ultimate_gain(trial: Callable[[float], T], critical: Callable[[T], bool],
                         params: TuningParams,
                         progress: Callable[[int], None] | None = None) -> Search[T]:
    """Raise kp from ``kp_min`` by ``bracket_factor`` until ``critical``, then bisect.

    Bisection is geometric and stops when hi / lo - 1 < ``kp_rel_tol``. ``progress(n)``
    is called after every trial with the number of trials so far.
    """
    count = 0

    def run(kp: float) -> T:
        nonlocal count
        out = trial(kp)
        count += 1
        if progress is not None:
            progress(count)
        return out

    kp = params.kp_min
    first = run(kp)
    if critical(first):
        raise TuningError(f'already oscillating at kp_min = {kp:g}; lower tuning.kp_min')
    lo = kp
    while True:
        kp = lo * params.bracket_factor
        if kp > params.kp_max * (1.0 + 1e-12):
            raise TuningError(f'no sustained oscillation for kp up to kp_max = '
                              f'{params.kp_max:g}')
        out = run(kp)
        if critical(out):
            hi, at_hi = kp, out
            break
        lo = kp
    while hi / lo - 1.0 > params.kp_rel_tol:
        mid = math.sqrt(lo * hi)
        out = run(mid)
        if critical(out):
            hi, at_hi = mid, out
        else:
            lo = mid
    return Search(lo, hi, at_hi, count)


def bracket_steps(params: TuningParams) -> int:
    """Upper bound on the number of trials of one :func:`search_ultimate_gain`."""
    up = math.ceil(math.log(params.kp_max / params.kp_min) / math.log(params.bracket_factor))
    down = math.ceil(math.log2(max(1.0, math.log(params.bracket_factor)
                                   / math.log1p(params.kp_rel_tol)))) + 1
    return up + 1 + down


def linear_crossing(matrix: Callable[[float], np.ndarray], dt_s: float, params: TuningParams,
                    scale: float = 1.0) -> tuple[float, float]:
    """Return (kcr, Tcr) where the spectral radius of ``matrix(kp)`` first crosses 1.

    The same bracket-and-bisect over kp as the simulated test, on the eigenvalues;
    ``scale`` multiplies kp before it reaches ``matrix`` (e.g. a valve gain, N/m), so the
    search range is always ``kp_min .. kp_max``. Tcr = 2 pi dt / |arg lambda| of the
    largest eigenvalue at the crossing. Bisection runs to a relative 1e-7.
    """
    def rho(kp: float) -> tuple[float, complex]:
        ev = np.linalg.eigvals(matrix(kp * scale))
        i = int(np.argmax(np.abs(ev)))
        return float(abs(ev[i])), complex(ev[i])

    fine = params.replace(kp_rel_tol=1e-7)
    s = search_ultimate_gain(rho, lambda r: r[0] >= 1.0, fine)
    angle = abs(math.atan2(s.at_hi[1].imag, s.at_hi[1].real))
    if angle < 1e-9:
        raise TuningError(f'the linear loop diverges without oscillating at kp = {s.hi:.4g} '
                          '(a real eigenvalue crosses +1)')
    return s.hi, 2.0 * math.pi * dt_s / angle


# ---------------------------------------------------------------- results


@dataclass(frozen=True)
class TuningResult:
    """The ultimate gain of one gear by one method, and the ZN gains it gives.

    Parameters
    ----------
    gear : str
        ``'nose'``, ``'left_main'`` or ``'right_main'``.
    method : str
        ``'simulation'`` (the nonlinear experiment) or ``'linear'`` (describing function
        and eigenvalues).
    kcr : float
        Ultimate gain, m of spool per m of strut error.
    tcr_s : float
        Ultimate period, s.
    spool_amplitude_m : float
        Spool amplitude the answer holds at: for ``linear`` the stated amplitude A; for
        ``simulation`` the measured mean cycle peak of the spool demand kcr |s|.
    strut_amplitude_m : float
        The corresponding strut-deflection amplitude, spool amplitude / kcr.
    loop_stiffness_n_per_m : float
        kappa = kcr |H| N(spool amplitude), the stiffness the valve loop adds to the strut
        at the crossing (|H|: :func:`valve_amplitude_gain`, 1 for an ideal valve); the
        amplitude-free quantity to compare between methods.
    bracket : tuple of float
        Final (lo, hi) of the search (kcr = hi).
    ratio_per_cycle : float
        Measured peak ratio per cycle at kcr (simulation; 1.0 for linear: |lambda| = 1).
    trials : int
        Simulated trials run (0 for ``linear``).

    """

    gear: str
    method: str
    kcr: float
    tcr_s: float
    spool_amplitude_m: float
    strut_amplitude_m: float
    loop_stiffness_n_per_m: float
    bracket: tuple[float, float]
    ratio_per_cycle: float
    trials: int

    def __post_init__(self) -> None:
        if self.gear not in GEARS or self.method not in ('simulation', 'linear'):
            raise ValueError(f'unknown gear or method: {self.gear!r}, {self.method!r}')
        if not (self.kcr > 0.0 and self.tcr_s > 0.0 and math.isfinite(self.kcr)
                and math.isfinite(self.tcr_s)):
            raise ValueError(f'kcr and tcr_s must be finite and > 0, got {self.kcr!r}, '
                             f'{self.tcr_s!r}')
        if len(self.bracket) != 2:
            raise ValueError(f'bracket must be (lo, hi), got {self.bracket!r}')

    @property
    def zn(self) -> ZnTable:
        """The ZN P, PI and PID gains from (kcr, Tcr)."""
        return zn_table(self.kcr, self.tcr_s)

    def to_dict(self) -> dict:
        """Return a JSON-ready dict (SI units; the ZN table included)."""
        return {'method': self.method, 'kcr': self.kcr, 'tcr_s': self.tcr_s,
                'spool_amplitude_m': self.spool_amplitude_m,
                'strut_amplitude_m': self.strut_amplitude_m,
                'loop_stiffness_n_per_m': self.loop_stiffness_n_per_m,
                'bracket': list(self.bracket), 'ratio_per_cycle': self.ratio_per_cycle,
                'trials': self.trials, 'zn': self.zn.to_dict()}


@dataclass(frozen=True)
class GearTuning:
    """Both answers for one gear, and the paper's gains beside them."""

    gear: str
    simulation: TuningResult
    linear: TuningResult
    paper: PidGains

    def to_dict(self) -> dict:
        """Return a JSON-ready dict."""
        return {'simulation': self.simulation.to_dict(), 'linear': self.linear.to_dict(),
                'paper': {**self.paper.to_dict(), 'implied': zn_implied(self.paper).to_dict()}}


@dataclass(frozen=True)
class TuningTable:
    """The tuning of every requested gear (in :data:`GEARS` order)."""

    config: TuneConfig
    gears: tuple[GearTuning, ...]

    def __getitem__(self, gear: str) -> GearTuning:
        for g in self.gears:
            if g.gear == gear:
                return g
        raise KeyError(f'gear {gear!r} was not tuned')

    def to_dict(self) -> dict:
        """Return ``{'gears': {gear: ...}, 'config': ...}``, JSON ready."""
        return {'gears': {g.gear: g.to_dict() for g in self.gears},
                'config': self.config.to_dict()}


# ---------------------------------------------------------------- the airframe experiment


def _gear_index(gear: str) -> int:
    if gear not in GEARS:
        raise ParameterError('gear', f'must be one of {", ".join(GEARS)}, got {gear!r}')
    return GEARS.index(gear)


def strut_response(config: TuneConfig, gear: str, kp: float) -> np.ndarray:
    """One trial on the airframe: the tuned gear's strut deflection (m) per step.

    The gear's controller with gains (kp, 0, 0), the other gears' valves at neutral, no
    runway; at t = 0 the gear's wheel is displaced so that its strut is extended by
    s0 = A / kp (A = the stated spool amplitude), everything else at rest.
    """
    gi = _gear_index(gear)
    pid_p = config.controller.per_gear()[gi]
    amp = config.tuning.spool_amplitude_fraction * _travel_m(config.plant, pid_p)
    n = int(round(config.tuning.duration_s / config.dt_s))
    plant = AirframePlant(config.plant, config.dt_s)
    x0 = np.zeros(N_STATE)
    x0[3 + gi] = -amp / kp          # s = ... - u_i: the wheel down by s0 extends the strut
    plant.reset(x0)
    pid = DiscretePid(pid_p.replace(gains=PidGains(kp, 0.0, 0.0)), config.dt_s)
    zero = np.zeros(3)
    cmd = np.zeros(3)
    out = np.empty(n)
    for k in range(n):
        s = plant.strut_deflection()[gi]
        out[k] = s
        cmd[gi] = pid.update(float(s))
        plant.step(cmd, zero, zero)
    return out


def simulated_ultimate_gain(config: TuneConfig, gear: str,
                            progress: Callable[[int], None] | None = None) -> TuningResult:
    """Return the ZN experiment on the nonlinear model (see the module docstring)."""
    gi = _gear_index(gear)
    tp = config.tuning
    pid_p = config.controller.per_gear()[gi]
    travel = _travel_m(config.plant, pid_p)
    amp = tp.spool_amplitude_fraction * travel

    def trial(kp: float) -> tuple[float, Oscillation]:
        rec = strut_response(config, gear, kp)
        return kp, measure_oscillation(rec, config.dt_s, tp, floor=tp.floor_fraction * amp / kp)

    s = search_ultimate_gain(trial, lambda r: r[1].at_or_above_critical, tp, progress)
    osc = s.at_hi[1]
    spool = s.hi * osc.amplitude
    k = config.plant.actuator.force_per_spool_squared_n_per_m2
    lag = valve_amplitude_gain(config.plant, config.dt_s, 2.0 * math.pi / osc.period_s)
    stiff = s.hi * lag * float(describing_function_n_per_m(k, travel, spool))
    return TuningResult(gear, 'simulation', s.hi, osc.period_s, spool, osc.amplitude, stiff,
                        (s.lo, s.hi), osc.ratio_per_cycle, s.trials)


def p_loop_matrix(config: TuneConfig, gear: str, stiffness_n_per_m: float) -> np.ndarray:
    """Discrete closed loop of a P controller whose loop stiffness kp dQ/dl is given.

    :func:`gear_hil.sim.stability.closed_loop_matrix` with the gear's gains (1, 0, 0), the
    valve slope ``force_sign * stiffness`` on that gear and 0 (passive) on the others. With
    ki = kd = 0 the six controller states evolve on their own (eigenvalues 1 and
    exp(-dt/Tf)) and stay zero in the experiment, so they are removed.
    """
    gi = _gear_index(gear)
    per = [p.replace(gains=PidGains(1.0, 0.0, 0.0)) for p in config.controller.per_gear()]
    ctrl = ControllerParams(*per)
    slope = np.zeros(3)
    slope[gi] = config.plant.actuator.force_sign * stiffness_n_per_m
    f = closed_loop_matrix(config.plant, ctrl, config.dt_s, slope)
    keep = np.r_[0:N_STATE, N_STATE + 6:f.shape[0]]   # drop 2 controller states x 3
    return f[np.ix_(keep, keep)]


def linear_ultimate_gain(config: TuneConfig, gear: str,
                         spool_amplitude_m: float | None = None) -> TuningResult:
    """Describing-function prediction of kcr and Tcr at a spool command amplitude.

    ``spool_amplitude_m`` (the command amplitude a) defaults to the stated amplitude A of
    ``config.tuning``. The crossing of the linear loop gives the critical loop stiffness
    kappa_cr and the frequency w_cr, both independent of amplitude; then
    kcr = kappa_cr / (|H(w_cr)| N(a)), with |H| the valve lag's amplitude ratio
    (:func:`valve_amplitude_gain`): the square law acts on the lagged spool, of amplitude
    |H| a, and N is proportional to amplitude below the travel limit. Exact in the
    describing-function sense for a <= L, or for any a with an ideal valve; above L with
    a lag it treats clip and square law as one nonlinearity ahead of the lag.
    """
    gi = _gear_index(gear)
    pid_p = config.controller.per_gear()[gi]
    travel = _travel_m(config.plant, pid_p)
    amp = (config.tuning.spool_amplitude_fraction * travel if spool_amplitude_m is None
           else float(spool_amplitude_m))
    n_eq = float(describing_function_n_per_m(
        config.plant.actuator.force_per_spool_squared_n_per_m2, travel, amp))
    # The loop matrix is affine in the stiffness: build it twice, not once per trial.
    f0 = p_loop_matrix(config, gear, 0.0)
    f1 = p_loop_matrix(config, gear, 1.0) - f0
    kp_at_n, tcr = linear_crossing(lambda k: f0 + k * f1, config.dt_s, config.tuning,
                                   scale=n_eq)
    stiff = kp_at_n * n_eq
    kcr = stiff / (valve_amplitude_gain(config.plant, config.dt_s, 2.0 * math.pi / tcr)
                   * n_eq)
    return TuningResult(gear, 'linear', kcr, tcr, amp, amp / kcr, stiff, (kcr, kcr), 1.0, 0)


def tune(config: TuneConfig, gears: tuple[str, ...] = GEARS,
         progress: Callable[[int, int], None] | None = None) -> TuningTable:
    """Tune each gear of ``gears``: simulation, linear prediction, paper gains.

    ``progress(done, total)`` counts simulated trials against an upper bound.
    """
    for g in gears:
        _gear_index(g)
    budget = bracket_steps(config.tuning)
    total = budget * len(gears)
    out = []
    for i, gear in enumerate(gears):
        report = None if progress is None else (lambda n, i=i: progress(i * budget + n, total))
        sim = simulated_ultimate_gain(config, gear, report)
        lin = linear_ultimate_gain(config, gear)
        out.append(GearTuning(gear, sim, lin, PAPER_GAINS[gear]))
        if progress is not None:
            progress((i + 1) * budget, total)
    return TuningTable(config, tuple(out))

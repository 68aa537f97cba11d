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

"""Controller safety: one gear's control law guarded against bad, stale and jumping data.

Pure: no rclpy and no clock reads. The node passes in each strut sample with its stamp
(simulation time, integer ns) and the time it arrived on a monotonic clock (integer ns),
and asks, from a timer, whether the data has gone stale. Each call returns a
:class:`Decision`: what to publish (a valve command and its stamp, or nothing) and whether
to report on /diagnostics now.

The law is any :class:`gear_control.law.ControlLaw` for one gear (the paper's PID is
:class:`gear_control.pid.PidLaw`); every law is wrapped alike.

Faults (each enters the *faulted* state: the safe position is commanded, the law is reset
-- for the PID, integrator and derivative memory -- and the status is ERROR):

``bad_sample``
    s or s_dot is NaN or infinite, |s| > ``strut_range_m`` or
    |s_dot| > ``strut_rate_range_m_per_s``. The sample is answered (its own stamp) with
    the safe position.
``clock_jump``
    The stamp went back by more than one step (e.g. a restarted plant whose timeline
    starts again lower), or forward by more than the stale timeout. The controller follows
    the new timeline: the sample is answered (its own stamp) with the safe position.
    A stamp equal to the last one, or one step older, is a duplicate and is ignored.
``stale``
    No sample arrived within the stale timeout (monotonic time, checked by
    :meth:`SafeController.check`; real time only). Each check then yields the safe
    position stamped ahead of the last sample by the elapsed time (on the step grid), so
    that it is the newest command a plant holding the newest command by stamp has.
``law_error``
    The law raised while it computed the command (a user's law with a bug, or a law
    that refuses a measurement it needs, such as a missing IMU sample). The sample is
    answered with the safe position; the message names the exception.

*Resuming.* After a fault, ``resume_after_samples`` consecutive good samples end it: the
ones before the last are answered with the safe position, the last one by the freshly
reset law (the PID: no integrator memory, and no derivative kick: its first update sets
e_(-1) = e_0), and the status goes back to OK. Any fault meanwhile starts the count again.

*End of the run.* The plant's last /diagnostics status (``plant_node: step loop``, ``step``
equal to ``steps_total``, recognised by :func:`end_of_run_step`) says that no more samples
will come:
:meth:`SafeController.end_of_data` disarms the stale check while the newest sample is
from that run (its step below ``steps_total``, whichever arrives first); a sample beyond
it or a jump back (a new run) arms it again.

*Output.* Every command is finite and within [-L, L] (L: ``limit_m``, for the PID its
``output_limit_m``): a non-finite output is replaced by the safe position, a finite one
clipped.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from gear_control.law import StrutSample
from gear_hil.base.errors import ParameterError, single_line
from gear_hil.base.gears import SAFE_VALVE_M
from gear_hil.base.params import param, Params
from gear_hil.base.status import PLANT_TASK, task_of
from gear_hil.base.steps import step_of, step_time_ns

#: The default stale timeout, in control periods (``strut_timeout_s`` = 0).
STALE_PERIODS = 5
#: The stale check runs this many times per stale timeout (timer period: timeout / 2).
CHECKS_PER_TIMEOUT = 2

OK = 'ok'                    #: a good sample answered by the PID
DUPLICATE = 'duplicate'      #: a repeated or one-step-older stamp, not answered
RECOVERING = 'recovering'    #: a good sample answered with the safe position, counting
IDLE = 'idle'                #: a check that found nothing to do
STALE = 'stale'
BAD_SAMPLE = 'bad_sample'
CLOCK_JUMP = 'clock_jump'
LAW_ERROR = 'law_error'
FAULTS = (STALE, BAD_SAMPLE, CLOCK_JUMP, LAW_ERROR)

#: Decision.report values: a status to publish now.
FAULT_REPORT, RESUMED_REPORT, PERIODIC_REPORT = 'fault', 'resumed', 'periodic'


def end_of_run_step(name: str, values: dict[str, str]) -> int | None:
    """Return the run's step count if a /diagnostics status is the plant's last one, else None.

    The plant's last status (``plant_node: step loop``, whatever the node's name) has
    ``step`` equal to ``steps_total``: the number of steps run, one more than the step of
    its last strut sample.

    Parameters
    ----------
    name : str
        The status name (``<node>: <task>``).
    values : dict of str to str
        Its key/value pairs.

    """
    step, total = values.get('step'), values.get('steps_total')
    if task_of(name) != PLANT_TASK or step is None or step != total:
        return None
    try:
        return int(step)
    except ValueError:
        return None


@dataclass(frozen=True)
class SafetyParams(Params):
    """Limits of the controller's input checks and its fault recovery.

    Parameters
    ----------
    strut_timeout_s : float
        Real time: strut data is stale after this long without a sample (monotonic
        time); a stamp jumping forward by more than this is a clock jump. 0 (default)
        means ``STALE_PERIODS`` (5) control periods. Otherwise it must exceed ``dt_s``.
    strut_range_m : float
        A sample with |s| above this is out of range. Default 0.5 m: beyond the stroke
        of any transport-aircraft strut (runs here see a few mm).
    strut_rate_range_m_per_s : float
        A sample with |s_dot| above this is out of range. Default 10 m/s: three times a
        hard landing's 3 m/s sink rate.
    resume_after_samples : int
        Consecutive good samples that end a fault; the last of them is answered by the
        freshly reset PID. Default 3 (3 ms at dt = 1 ms).
    imu_wait_s : float
        A controller node whose law needs the airframe IMU refuses to run (exit code 2)
        once the gear's strut samples have come this long (steady clock, from the first)
        and its IMU topic has never had a publisher: the plant or rig bridge has no IMU.
        Default 2 s.

    """

    strut_timeout_s: float = param(
        0.0, 'real time: strut data is stale after this long without a sample (steady '
        'clock), and a stamp jumping forward by more is a clock jump; 0: 5 control periods',
        unit='s', min=0.0, max=10.0)
    strut_range_m: float = param(0.5, 'a strut sample with |s| above this is out of range',
                                 unit='m', min=0.0, min_exclusive=True)
    strut_rate_range_m_per_s: float = param(
        10.0, 'a strut sample with |s_dot| above this is out of range', unit='m/s',
        min=0.0, min_exclusive=True)
    resume_after_samples: int = param(
        3, 'consecutive good samples that end a fault (the last answered by the reset PID)',
        min=1, max=100000)
    imu_wait_s: float = param(
        2.0, 'a law that needs the airframe IMU refuses to run (exit 2) once strut samples '
        'have come this long (steady clock) and the IMU topic never had a publisher', unit='s',
        min=0.1, max=600.0)

    def timeout_s(self, dt_s: float) -> float:
        """Return the stale timeout in effect at control period ``dt_s`` (s)."""
        return self.strut_timeout_s if self.strut_timeout_s > 0.0 else STALE_PERIODS * dt_s

    def check(self, dt_s: float, prefix: str = '') -> None:
        """Raise ParameterError if an explicit timeout is not longer than one period."""
        if 0.0 < self.strut_timeout_s <= dt_s:
            raise ParameterError(f'{prefix}strut_timeout_s', f'must be > dt_s ({dt_s:g} s) '
                                 f'or 0 (5 periods), got {self.strut_timeout_s!r}')


@dataclass(frozen=True)
class Decision:
    """What to do after one sample or one stale check.

    Attributes
    ----------
    condition : str
        ``ok``, ``duplicate``, ``recovering``, ``idle`` or a fault
        (``stale``, ``bad_sample``, ``clock_jump``).
    command_m : float or None
        Valve command to publish (m), within the valve limit; None: publish nothing.
    stamp_ns : int
        Stamp of that command and of a status report (simulation time, ns).
    report : str or None
        ``fault`` (a fault began or changed kind), ``resumed``, ``periodic`` (the 1 Hz
        status) or None: whether to publish a /diagnostics status now.

    """

    condition: str
    command_m: float | None
    stamp_ns: int
    report: str | None = None


class SafeController:
    """One gear's control law with input checks, stale detection and fault recovery.

    Parameters
    ----------
    law : ControlLaw
        One gear's law (not a bank): ``reset()`` and ``update(StrutSample)``.
    params : SafetyParams
        Limits and recovery.
    dt_s : float
        The control period (s), the law's.
    limit_m : float
        Every command is clipped to [-limit_m, limit_m] (m).
    passive : bool, optional
        Command the safe position at every sample (the passive gear); the checks and
        reports stay on.

    """

    def __init__(self, law, params: SafetyParams, *, dt_s: float, limit_m: float,
                 passive: bool = False):
        if not (callable(getattr(law, 'update', None)) and callable(getattr(law, 'reset', None))):
            raise TypeError(f'law must have reset() and update(sample), got {law!r}')
        if getattr(law, 'shape', ()) != ():
            raise TypeError("law must be a single gear's law, not a bank")
        if not isinstance(params, SafetyParams):
            raise TypeError(f'params must be SafetyParams, got {type(params).__name__}')
        if not (math.isfinite(dt_s) and dt_s > 0.0 and math.isfinite(limit_m) and limit_m > 0.0):
            raise ValueError(f'dt_s and limit_m must be finite and > 0, got {dt_s!r}, {limit_m!r}')
        params.check(dt_s)
        self.law = law
        self.needs_imu = bool(getattr(law, 'needs_imu', False))
        self.dt_s = float(dt_s)
        self.params = params
        self.passive = bool(passive)
        self.limit_m = float(limit_m)
        self._dt_ns = dt_s * 1e9
        self.timeout_s = params.timeout_s(dt_s)
        self._timeout_ns = int(round(self.timeout_s * 1e9))
        self.check_period_s = self.timeout_s / CHECKS_PER_TIMEOUT
        self._every = max(1, int(round(1.0 / dt_s)))  # answers per periodic status
        self.fault: str | None = None       # the current fault, None when running
        self.detail = ''                    # what the current fault is about
        self._good = 0                      # consecutive good samples while faulted
        self._last_k: int | None = None     # step of the last answered sample
        self._last_arrival_ns = 0           # monotonic arrival time of that sample
        self._stale_k = -1                  # step of the newest stale command sent
        self._stale_report_ns = 0           # monotonic time of the last stale status
        self._end_k: int | None = None      # steps of a run the plant said is over
        self.counters = {'answered': 0, 'duplicates': 0, 'stale': 0, 'bad_samples': 0,
                         'clock_jumps': 0, 'law_errors': 0, 'resumed': 0}

    # ------------------------------------------------------------------ decisions

    def sample(self, t_ns: int, s_m: float, s_dot_m_per_s: float, now_ns: int,
               force_n: float = math.nan, accel_m_per_s2: float = math.nan) -> Decision:
        """Decide the answer to the strut sample stamped ``t_ns`` arriving at ``now_ns``.

        Parameters
        ----------
        t_ns : int
            The sample's stamp (simulation time, ns).
        s_m, s_dot_m_per_s : float
            Strut deflection (m) and rate (m/s).
        now_ns : int
            Arrival time on the caller's monotonic clock (ns).
        force_n, accel_m_per_s2 : float, optional
            The sample's active force Q (N) and attachment acceleration (m/s^2; NaN: no
            IMU), passed to the law as they are.

        """
        k = step_of(t_ns, self.dt_s)
        last = self._last_k
        if last is not None and last - 1 <= k <= last:
            self.counters['duplicates'] += 1
            return Decision(DUPLICATE, None, t_ns)
        self._last_k, self._last_arrival_ns = k, now_ns
        self.counters['answered'] += 1
        fault = None
        if last is not None and (k < last - 1 or (k - last) * self._dt_ns > self._timeout_ns):
            self.counters['clock_jumps'] += 1
            fault = CLOCK_JUMP, (f'stamp jumped from {self._seconds(last)} s to '
                                 f'{self._seconds(k)} s')
            if k < last:  # a new timeline: stale commands restart from it, a new run
                self._stale_k, self._end_k = -1, None
        bad = None
        if not self._good_values(s_m, s_dot_m_per_s):
            bad = (BAD_SAMPLE, f's = {s_m!r} m, s_dot = {s_dot_m_per_s!r} m/s '
                   f'(limits {self.params.strut_range_m:g} m, '
                   f'{self.params.strut_rate_range_m_per_s:g} m/s)')
        elif self.needs_imu and not math.isfinite(accel_m_per_s2):
            bad = (BAD_SAMPLE, f'attachment acceleration {accel_m_per_s2!r} m/s^2: no IMU '
                   'sample of this stamp, and the law needs one')
        if bad is not None:
            self.counters['bad_samples'] += 1
            fault = fault or bad
        if fault is not None:
            return Decision(fault[0], SAFE_VALVE_M, t_ns, self._enter(*fault))
        report = PERIODIC_REPORT if self.counters['answered'] % self._every == 0 else None
        resumed = self.fault is not None
        if resumed:
            self._good += 1
            if self._good < self.params.resume_after_samples:
                return Decision(RECOVERING, SAFE_VALVE_M, t_ns, report)
        try:
            command = self._command(StrutSample(t_ns, s_m, s_dot_m_per_s, force_n,
                                                accel_m_per_s2))
        except Exception as exc:  # any law's failure is a fault, never a dead node
            self.counters['law_errors'] += 1
            detail = single_line(f'{type(exc).__name__}: {exc}')
            return Decision(LAW_ERROR, SAFE_VALVE_M, t_ns, self._enter(LAW_ERROR, detail))
        if resumed:
            self.fault, self.detail = None, ''
            self.counters['resumed'] += 1
            report = RESUMED_REPORT
        return Decision(OK, command, t_ns, report)

    def check(self, now_ns: int) -> Decision:
        """Decide, at monotonic time ``now_ns``, whether the strut data has gone stale.

        Before the first sample nothing is stale (the plant has not started), nor after
        the end of the run (:meth:`end_of_data`).
        """
        if self._last_k is None or (self._end_k is not None and self._last_k < self._end_k):
            return Decision(IDLE, None, 0)
        elapsed = now_ns - self._last_arrival_ns
        k = self._last_k + max(0, int(elapsed // self._dt_ns))
        stamp = self._stamp(k)
        if elapsed <= self._timeout_ns:
            return Decision(IDLE, None, stamp)
        report = None
        if self.fault != STALE:
            self.counters['stale'] += 1
            report = self._enter(STALE, '')
            self._stale_report_ns = now_ns
        elif now_ns - self._stale_report_ns >= 1_000_000_000:
            report, self._stale_report_ns = PERIODIC_REPORT, now_ns
        self.detail = (f'no strut sample for {elapsed / 1e6:.1f} ms '
                       f'(timeout {self.timeout_s * 1e3:g} ms)')
        if k <= self._stale_k:
            return Decision(STALE, None, stamp, report)
        self._stale_k = k
        return Decision(STALE, SAFE_VALVE_M, stamp, report)

    def end_of_data(self, n_steps: int) -> None:
        """Note that the plant finished its run of ``n_steps`` steps (samples 0 .. n - 1).

        No stale fault follows while the newest sample is one of that run's.
        """
        self._end_k = int(n_steps)

    # ------------------------------------------------------------------ state

    @property
    def faulted(self) -> bool:
        """Whether a fault is active (the safe position is commanded)."""
        return self.fault is not None

    @property
    def message(self) -> str:
        """One-line status: ``running``, or the fault and what it is about."""
        return 'running' if self.fault is None else f'{self.fault}: {self.detail}'

    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the last strut sample answered (None before the first)."""
        return None if self._last_k is None else self._stamp(self._last_k)

    def status_values(self) -> dict[str, object]:
        """Counters and state for the /diagnostics status."""
        try:
            saturated = bool(self.law.terms().get('saturated', False))
        except Exception:  # no terms(), or a user's that fails: the status goes out anyway
            saturated = False
        return {**self.counters, 'fault': self.fault or 'none', 'saturated': saturated}

    def limit(self, value_m: float) -> float:
        """Return ``value_m`` clipped to the valve limit; the safe position if not finite."""
        if not math.isfinite(value_m):
            return SAFE_VALVE_M
        return min(self.limit_m, max(-self.limit_m, value_m))

    def usable(self, s_m: float, s_dot_m_per_s: float,
               accel_m_per_s2: float = math.nan) -> bool:
        """Return whether a sample's values pass :meth:`sample`'s checks (the IMU's if needed)."""
        return self._good_values(s_m, s_dot_m_per_s) and (
            not self.needs_imu or math.isfinite(accel_m_per_s2))

    # ------------------------------------------------------------------ internals

    def _good_values(self, s_m: float, s_dot_m_per_s: float) -> bool:
        # abs() of NaN compares False, so a NaN fails both tests.
        return (abs(s_m) <= self.params.strut_range_m
                and abs(s_dot_m_per_s) <= self.params.strut_rate_range_m_per_s)

    def _enter(self, kind: str, detail: str) -> str | None:
        """Enter (or stay in) fault ``kind``; return ``fault`` if that is news."""
        try:
            self.law.reset()
        except Exception as exc:  # a user's reset that fails: the fault stands, named
            self.counters['law_errors'] += 1
            detail = single_line(f'{detail}; reset raised {type(exc).__name__}: {exc}')
        self._good = 0
        news = self.fault != kind
        self.fault, self.detail = kind, detail
        return FAULT_REPORT if news else None

    def _command(self, sample: StrutSample) -> float:
        return SAFE_VALVE_M if self.passive else self.limit(float(self.law.update(sample)))

    def _stamp(self, k: int) -> int:
        # As gear_hil.contract.messages.step_time_ns, the stamps the plant sends (same rounding).
        return step_time_ns(k, self.dt_s)

    def _seconds(self, k: int) -> str:
        return f'{self._stamp(k) / 1e9:.6g}'

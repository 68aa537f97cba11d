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

"""Parameters of the per-gear PID controllers (model spec section 3, eqs. 17-21).

Each of the three gears (:data:`~gear_hil.base.gears.GEARS`) has its own PID controller
acting on its own shock-strut deflection ``s`` (m) and commanding a servo-valve spool
displacement ``l`` (m)::

    e = r - s,   l = kp e + ki * integral(e dt) + kd de_f/dt

The gains are the paper's Ziegler-Nichols values (:data:`NOSE_GAINS`, :data:`MAIN_GAINS`).
The paper gives no derivative filter, valve travel or anti-windup; the defaults chosen
here are justified on :class:`PidParams`.
"""

from __future__ import annotations

from dataclasses import dataclass

from gear_hil.base.params import param, Params

#: Anti-windup strategies understood by :class:`~gear_control.pid.DiscretePid`.
ANTI_WINDUP_CHOICES: tuple[str, str] = ('conditional_integration', 'none')


@dataclass(frozen=True)
class PidGains(Params):
    """PID gains from strut deflection error (m) to spool displacement (m).

    Parameters
    ----------
    kp : float
        Proportional gain, m of spool per m of strut error (dimensionless).
    ki_per_s : float
        Integral gain, m of spool per (m of strut error x s), i.e. 1/s.
    kd_s : float
        Derivative gain, m of spool per (m/s of strut error rate), i.e. s.

    """

    kp: float = param(0.6, 'proportional gain (m spool per m strut error)', unit='m/m',
                      min=0.0)
    ki_per_s: float = param(190.0, 'integral gain (m spool per m strut error per s)',
                            unit='1/s', min=0.0)
    kd_s: float = param(0.00001, 'derivative gain (m spool per m/s strut error rate)',
                        unit='s', min=0.0)


#: Nose-gear gains of the paper (spec section 3 table).
NOSE_GAINS = PidGains(0.1, 1.0, 0.0025)

#: Left- and right-main-gear gains of the paper (spec section 3 table).
MAIN_GAINS = PidGains(0.6, 190.0, 0.00001)


@dataclass(frozen=True)
class PidParams(Params):
    """One gear's PID controller: gains, set point, derivative filter, limit, anti-windup.

    Parameters
    ----------
    gains : PidGains
        The PID gains; the default is :data:`MAIN_GAINS` (two of the three gears).
    reference_m : float
        Strut deflection set point r (m); 0 regulates about static equilibrium (eq. 18).
    derivative_filter_time_constant_s : float
        Time constant Tf of the first-order low-pass on the derivative path,
        ``kd s / (1 + Tf s)``. 0 gives an unfiltered backward difference.
    output_limit_m : float
        Servo-valve spool travel L; the output is clipped to [-L, L].
    anti_windup : str
        ``'conditional_integration'`` or ``'none'`` (integrate regardless of saturation;
        kept to reproduce a limit-free textbook PID and as a reference).

    Notes
    -----
    **Derivative filter, default Tf = 2.5 ms.** The nose gear's derivative time is
    Td = kd/kp = 25 ms, so Tf = 2.5 ms gives Td/Tf = N = 10, inside the usual 8-20 range
    (Astrom and Hagglund, *Advanced PID Control*, 2006, section 3.3). Its corner,
    1/(2 pi Tf) = 64 Hz, is three times the ~20 Hz wheel-hop mode (phase lag there
    atan(2 pi 20 Tf) = 17 deg) and 60 times the ~1 Hz airframe modes (lag < 1 deg), while
    still well below the 500 Hz Nyquist frequency at dt = 1 ms, so it really does cap the
    high-frequency derivative gain at kd/Tf (1.0 m/m on the nose, 0.004 m/m on the mains)
    instead of the 2 kd/dt of a raw backward difference. The discrete filter pole is
    exp(-dt/Tf) = 0.67 at dt = 1 ms. On the mains Td = 17 us and the derivative term is
    negligible whatever Tf is.

    **Anti-windup, default conditional integration (clamping).** While the output is
    saturated the integrator is not allowed to move further in the saturating direction
    (it may still unwind), and the integral term itself is clamped to [-L, L], since an
    integral term beyond the valve travel can never be needed in steady state. This is
    parameter-free and independent of dt. Back-calculation was rejected: its usual
    tracking time constant Tt = sqrt(Ti Td) is 0.23 ms on the mains (Ti = kp/ki = 3.2 ms),
    below dt = 1 ms, where the discrete tracking loop (gain dt/Tt > 2) is unstable, so Tt
    would become one more dt-dependent tuning knob.

    **Valve travel, default L = 1 mm** (+/- 1 mm of spool travel, a typical servo-valve
    stroke; the paper gives none).

    """

    gains: PidGains = param(MAIN_GAINS, 'PID gains')
    reference_m: float = param(0.0, 'strut deflection set point r', unit='m')
    derivative_filter_time_constant_s: float = param(
        0.0025, 'time constant of the first-order low-pass on the derivative path '
        '(0: unfiltered backward difference)', unit='s', min=0.0)
    output_limit_m: float = param(0.001, 'servo-valve spool travel: output clipped to '
                                  '[-limit, limit]', unit='m', min=0.0, min_exclusive=True)
    anti_windup: str = param('conditional_integration', 'anti-windup strategy',
                             choices=ANTI_WINDUP_CHOICES)


@dataclass(frozen=True)
class ControllerParams(Params):
    """The three independent per-gear controllers, with the paper's gains as defaults."""

    nose: PidParams = param(PidParams(gains=NOSE_GAINS), 'nose-gear PID controller')
    left_main: PidParams = param(PidParams(gains=MAIN_GAINS), 'left-main-gear PID controller')
    right_main: PidParams = param(PidParams(gains=MAIN_GAINS),
                                  'right-main-gear PID controller')

    def per_gear(self) -> tuple[PidParams, PidParams, PidParams]:
        """Return the three gears' parameters in bank order (:data:`GEARS` of gear_hil.base)."""
        return (self.nose, self.left_main, self.right_main)

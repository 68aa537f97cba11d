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

"""Servo-valve active force (model.md §3): travel limit, optional lag and transport delay.

The valve is sampled at t_k with the controller's command l_k, which is held over
[t_k, t_k + dt). In order:

1. the command is clipped to the spool travel limit;
2. a transport delay of ``round(transport_delay_s / dt)`` whole steps is applied
   (the queue starts at neutral, l = 0);
3. an optional first-order lag ``tau dl/dt = l_cmd - l`` is integrated exactly over the
   step, and the force uses the spool's *mean* position over the step, so the lag tends
   continuously to the ideal valve as tau -> 0;
4. Q = sign K l |l|, K = ka (Cd w)^2 (p_supply - p_return) / rho (eqs. 15-16).
"""

from __future__ import annotations

import math

from gear_sim.params import ActuatorParams
import numpy as np


class ServoValve:
    """Three (or a batch of three) servo valves with shared constants."""

    def __init__(self, params: ActuatorParams, dt_s: float, shape: tuple[int, ...] = (3,)):
        if not dt_s > 0.0:
            raise ValueError(f'dt_s must be > 0, got {dt_s!r}')
        self.params = params
        self.gain_n_per_m2 = params.force_sign * params.force_per_spool_squared_n_per_m2
        self.limit_m = params.spool_limit_m
        self.delay_steps = int(round(params.transport_delay_s / dt_s))
        self._queue = np.zeros((self.delay_steps,) + tuple(shape))
        self._head = 0
        tau = params.valve_time_constant_s
        self._lag = math.exp(-dt_s / tau) if tau > 0.0 else None
        # Weight of the initial offset in the step-mean of the lagged spool position.
        self._mean_w = tau / dt_s * (1.0 - self._lag) if tau > 0.0 else 0.0
        self.spool_m = np.zeros(shape)
        # Constants at the full valve shape (same-shape ufuncs are the cheapest) and
        # scratch, so that a step allocates nothing.
        self._lo = np.full(shape, -self.limit_m)
        self._hi = np.full(shape, self.limit_m)
        self._gain = np.full(shape, self.gain_n_per_m2)
        self._cmd = np.zeros(shape)
        self._delayed = np.zeros(shape)
        self._offset = np.zeros(shape)
        self._mean = np.zeros(shape)
        self._abs = np.zeros(shape)

    def reset(self) -> None:
        """Return every valve to neutral and empty the delay line."""
        self._queue[...] = 0.0
        self.spool_m[...] = 0.0

    def force(self, command_m, out: np.ndarray | None = None) -> np.ndarray:
        """Return the active force Q (N) held over this step; advances the valve state.

        ``out``, if given (an array of the valve shape), receives Q and is returned;
        otherwise Q is a new array.
        """
        cmd = np.maximum(command_m, self._lo, out=self._cmd)   # 1. travel limit
        np.minimum(cmd, self._hi, out=cmd)
        if self.delay_steps:                                   # 2. transport delay
            slot = self._queue[self._head]
            self._delayed[...] = slot
            slot[...] = cmd
            self._head = (self._head + 1) % self.delay_steps
            cmd = self._delayed
        if self._lag is None:                                  # 3. ideal valve, or lag
            spool = self.spool_m
            spool[...] = cmd
        else:
            offset = np.subtract(self.spool_m, cmd, out=self._offset)
            spool = np.multiply(offset, self._mean_w, out=self._mean)  # mean over the step
            spool += cmd
            np.multiply(offset, self._lag, out=self.spool_m)           # end of the step
            self.spool_m += cmd
        if out is None:                                        # 4. Q = sign K l |l|
            out = np.empty(spool.shape)
        np.multiply(spool, self._gain, out=out)
        out *= np.abs(spool, out=self._abs)
        return out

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

"""The bridge's step and its safety duties (pure: no rclpy, no clock; docs/hardware.md).

Each step k of the real-time loop, :meth:`BridgeCore.step`:

1. reads the driver's sample, the measurement of t_k, and hands it to the outbox to be
   published stamped t_k = round(k dt) (the IMU first, then /clock and the struts, then
   the airframe);
2. takes each gear's newest valve command by stamp (gear_hil.nodes.command_guard): the
   safe position (neutral, 0 m) when it is missing, stale (older than
   ``command_timeout_s``) or non-finite; a command stamped in the future is ignored;
3. clips it to the spool travel, counts the clipping, and writes it to the driver;
4. reports each gear's entry into and exit from the safe position at once, an e-stop as
   an ERROR, and the counters every ``diagnostics_period_s``.

Commands arrive from the executor thread (:meth:`BridgeCore.command`) while the stepping
thread steps: they share one lock.
"""

from __future__ import annotations

import math
import threading
from typing import Protocol

from gear_bridge.driver import Driver, Sample
from gear_bridge.params import BridgeParams
from gear_hil.base.gears import GEARS
from gear_hil.contract.topics import ERROR, step_of
from gear_hil.nodes.command_guard import (CommandGuard, running_status, Status, timeout_steps,
                                          transition_status)
import numpy as np


class Outbox(Protocol):
    """Where a step's messages go (the node's publishers)."""

    def sample(self, k: int, sample: Sample) -> None:
        """Publish the measurement of step k, stamped t_k."""

    def status(self, k: int, status: Status) -> None:
        """Publish a /diagnostics status stamped t_k."""


class BridgeCore:
    """The steps of one bridge: sample, guard, clip, write, report."""

    def __init__(self, cfg: BridgeParams, driver: Driver, out: Outbox):
        self.cfg, self.driver, self.out = cfg, driver, out
        self.k = int(round(cfg.start_time_s / cfg.dt_s))
        self.guard = CommandGuard(len(GEARS), timeout_steps(cfg.command_timeout_s, cfg.dt_s),
                                  cfg.spool_limit_m, start_step=self.k)
        self._lock = threading.Lock()
        self._period = max(1, int(round(cfg.diagnostics_period_s / cfg.dt_s)))
        self._estop = False

    def command(self, gear_index: int, t_ns: int, spool_m: float | None) -> None:
        """Take a valve command for the sample of ``t_ns`` (None: malformed, non-finite)."""
        with self._lock:
            self.guard.update(gear_index, step_of(t_ns, self.cfg.dt_s),
                              math.nan if spool_m is None else spool_m)

    def step(self) -> np.ndarray:
        """Run step k (see the module docstring); return the spool commands written (m)."""
        k = self.k
        sample = self.driver.read()
        self.out.sample(k, sample)
        with self._lock:
            guarded = self.guard.select(k)
        commands = np.clip(guarded.commands_m, -self.cfg.spool_limit_m, self.cfg.spool_limit_m)
        self.driver.write(commands)
        for tr in guarded.transitions:  # into or out of the safe position: say so now
            self.out.status(k, transition_status(tr, GEARS, self.cfg.dt_s))
        if sample.estop != self._estop:
            self._estop = sample.estop
            self.out.status(k, self.status(k))
        elif k % self._period == 0:
            self.out.status(k, self.status(k))
        self.k = k + 1
        return commands

    def resume(self, k: int) -> None:
        """Go on from step ``k``, never back.

        On re-activation after a pause the steps the pause took are skipped, so that the
        stamps keep tracking the clock.
        """
        with self._lock:
            self.k = max(self.k, int(k))
            self.guard.step = max(self.guard.step, self.k - 1)  # the next answers are not future

    def status(self, k: int) -> Status:
        """Return the periodic report: an e-stop, else the guard's (gear_hil's plant's)."""
        with self._lock:
            status = running_status(self.guard, GEARS, {'step': k}, {})
        if self._estop:
            return Status(ERROR, 'e-stop engaged (the rig hardware)', status.values)
        return status

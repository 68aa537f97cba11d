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

"""The plant's run (pure): the airframe core, its inputs, and what each step sends.

plant_node (gear_sim.node) is the ROS shell around :class:`PlantLoop`: it hands the loop
every input and the loop hands back, through an :class:`Outbox` (the node's publishers),
what to send and in which order. The step itself is :meth:`gear_sim.AirframePlant.step`,
shared with the offline simulator. The loop reads no clock of its own: the node gives it
one (``time.perf_counter``) with its logger and its ``done`` future. In real time the
executor thread adds inputs while the stepping thread takes them: they share one lock.
"""

from __future__ import annotations

import math
import threading
from typing import Callable, Protocol

from gear_hil.base.gears import GEARS
from gear_hil.base.status import frequency_values
from gear_hil.contract.node_params import PlantNodeParams
from gear_hil.contract.topics import step_of
from gear_hil.nodes.command_guard import Status, transition_status
from gear_hil.nodes.deadlines import SteppingThread
from gear_hil.nodes.lockstep import PlantInputs, StepInputs
from gear_hil.nodes.telemetry import finish_message, TimingTelemetry
from gear_sim import AirframePlant, OUTPUTS, ROW
from gear_sim.emulator import emulator_for, sensed
import numpy as np


class Outbox(Protocol):
    """Where the run's messages go (the node's publishers), called in the run's order."""

    def sample(self, k: int, struts: list[tuple[int, float, float, float, float]]) -> None:
        """Publish /clock and the strut samples (gear index, s, s_dot, Q, a) of t_k.

        a is the attachment acceleration for the IMU topic, or None when it is off.
        """

    def airframe(self, k: int, signals: dict[str, float]) -> None:
        """Publish /airframe/state and /airframe/accel of step k."""

    def status(self, k: int, status: Status) -> None:
        """Publish a /diagnostics status stamped t_k."""

    def fail(self) -> None:
        """End the run with exit code 1."""


class PlantLoop:
    """The steps k0 .. n_steps - 1 of one plant_node run, in either timing mode.

    ``done`` is the node's future: set to True after the last step (``out.fail`` sets
    it False); ``log`` its logger; ``clock`` the wall clock (s) the run is timed on.
    """

    def __init__(self, cfg: PlantNodeParams, out: Outbox, log, done,
                 clock: Callable[[], float]):
        self.cfg, self.out, self.log, self.done, self.clock = cfg, out, log, done, clock
        self.core = AirframePlant(cfg.plant, cfg.dt_s)
        self.n_steps = int(round(cfg.duration_s / cfg.dt_s))
        self.core.step_index = self.k0 = int(round(cfg.start_time_s / cfg.dt_s))
        self.inputs = PlantInputs(len(GEARS), cfg.dt_s, cfg.command_timeout_s,
                                  cfg.plant.actuator.spool_limit_m, cfg.realtime, self.k0)
        self.gate, self.guard = self.inputs.gate, self.inputs.guard
        self.emulator = emulator_for(cfg.emulator, len(GEARS), hold=not cfg.realtime)
        self.row = np.zeros(ROW)
        self.telemetry = TimingTelemetry(cfg.dt_s)
        self.started, self.stepper = False, None
        self._inputs = threading.Lock()  # real time: inputs shared with the stepping thread

    def start(self) -> None:
        """Send the first sample: the run starts (lockstep: on the controllers' answers)."""
        self.log.info(f'peers connected; running {self.n_steps} steps, '
                      f'{"real time" if self.cfg.realtime else "lockstep"}')
        self._t0 = self.clock()
        self._window = (self.k0, self._t0)  # the step and wall time of the last report
        self.round_trip_s: list[float] = []
        self._sample(self.k0)
        self.started = True

    def stepping_thread(self, on_error: Callable[[BaseException], None],
                        on_start: Callable[[], None] | None = None) -> SteppingThread:
        """Real time: return the thread (not started) that runs a step at each deadline."""
        self.stepper = SteppingThread(self.cfg.dt_s, self._tick, self.done.done, on_error,
                                      clock=self.clock, name='plant-step', on_start=on_start)
        return self.stepper

    def _sample(self, k: int) -> None:
        """Send /clock and the strut samples of t_k (effort: the force held until t_k).

        With ``publish_imu``, each gear's IMU sample of t_k goes with its strut sample.
        """
        self._sent = self.clock()
        accel = self.core.attachment_accel() if self.cfg.publish_imu else None
        s, sd, a, sent = sensed(self.emulator, *self.core.strut(), accel)
        force = self.row[ROW - 3:]
        self.out.sample(k, [(i, s[i], sd[i], force[i], None if a is None else a[i])
                            for i in range(len(GEARS))
                            if sent[i]])  # a dropout (emulator, real time): not sent

    def read(self, parse, msg, what: str):
        """Return ``parse(msg)``, or None for a malformed message: counted, the first logged."""
        try:
            return parse(msg)
        except ValueError as exc:
            self.malformed(exc, what)
            return None

    def malformed(self, exc: Exception, what: str) -> None:
        """Count a malformed message (``exc`` says why); log the first, with ``what``."""
        with self._inputs:
            first = self.inputs.add_malformed()
        if first:  # one line, not one per message; the status counts them all
            self.log.warning(f'malformed message ({exc}): {what}')

    def add_runway(self, t_ns: int, sample) -> None:
        """Record the runway sample (elevation, rate) stamped ``t_ns``; lockstep: advance."""
        with self._inputs:  # real time: the stepping thread takes from the same inputs
            self.inputs.add_runway(step_of(t_ns, self.cfg.dt_s), *sample)
        self.advance()

    def add_command(self, i: int, t_ns: int, l_cmd: float | None) -> None:
        """Record gear i's valve command (None: malformed, non-finite); lockstep: advance."""
        k, l_cmd = step_of(t_ns, self.cfg.dt_s), math.nan if l_cmd is None else l_cmd
        with self._inputs:
            resumed = self.inputs.add_command(i, k, l_cmd)
        if resumed:
            self.log.info(f'gear {GEARS[i]}: its controller answers again')
        self.advance()

    def watch(self) -> None:
        """Lockstep: end the run, or make gears passive, if a step waits too long."""
        cfg = self.cfg
        loss = self.inputs.watchdog(
            self.clock() - self._sent, cfg.controller_timeout_s,
            cfg.on_controller_loss == 'passive', GEARS, cfg.dt_s) \
            if self.started and not self.done.done() else None
        if loss is not None:
            self._status(self.gate.next_step, loss[0], error=True)
            if loss[1]:
                self.out.fail()
            self.advance()

    def advance(self) -> None:
        """Lockstep: take every step whose inputs are all in."""
        while self.started and not self.done.done() and (step := self.inputs.take()):
            self.round_trip_s.append(self.clock() - self._sent)
            self._step(step)

    def _tick(self) -> None:
        if self.done.done():
            return
        self.telemetry.tick(self.clock())
        with self._inputs:  # the executor thread writes them
            step = self.inputs.take_at(self.core.step_index)
        self.telemetry.add_inputs(step.command_age_steps, step.runway_held)
        self._step(step)

    def _step(self, step: StepInputs) -> None:
        k = self.core.step_index
        for tr in step.commands.transitions:  # into or out of the safe position: say so now
            self._status(tr.step, transition_status(tr, GEARS, self.cfg.dt_s))
        self.core.step(step.commands.commands_m, step.elevation_m, step.rate_m_per_s,
                       record=self.row)
        if k + 1 < self.n_steps:
            # The next sample first: the controllers start on it while step k is published.
            self._sample(k + 1)
        if k + 1 == self.n_steps:
            self._diagnose(k + 1)  # before the last airframe messages, so it is recorded
        self.out.airframe(k, dict(zip(OUTPUTS, self.core.outputs(self.row).values.tolist())))
        k += 1
        if k % max(1, int(round(1.0 / self.cfg.dt_s))) == 0 and k < self.n_steps:
            self._diagnose(k)
        if k >= self.n_steps:
            self.log.info(finish_message(
                k - self.k0, self.clock() - self._t0,
                None if self.cfg.realtime else self.round_trip_s))
            self.done.set_result(True)

    def _diagnose(self, k: int) -> None:
        """Report; in real time with the step rate as diagnostic_updater's FrequencyStatus."""
        self.log.info(f'progress {k}/{self.n_steps}')
        values = {'step': k, 'steps_total': self.n_steps}
        if self.cfg.realtime:
            self.telemetry.overrun_steps = self.stepper.deadlines.overrun_steps
            now, (k_last, t_last) = self.clock(), self._window
            self._window = (k, now)
            values.update(frequency_values(k - k_last, k - self.k0, now - t_last,
                                           1.0 / self.cfg.dt_s))
        self._status(k, self.inputs.status(GEARS, values,
                                           self.telemetry.summary() if self.cfg.realtime else {}))

    def _status(self, k: int, status: Status, error: bool = False) -> None:
        if status.log and error:  # rclpy: one severity per call site
            self.log.error(status.log)
        elif status.log:
            self.log.warning(status.log)
        self.out.status(k, status)

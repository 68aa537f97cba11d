"""plant_node: the airframe plant over DDS (a thin shell over gear_sim.AirframePlant).

Lockstep (default): the time master. It publishes /clock and the strut samples of t_k and
advances only when it holds the runway excitation and all three valve commands for t_k.
Real time: it steps on the wall clock at 1/dt, applying the latest commands (zero-order
hold). Safety (gear_hil.nodes.lockstep.PlantInputs), emulator (gear_sim.emulator): see
docs/interfaces.md, "Plant-side safety" and "Hardware emulator".
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
from rclpy.node import Node
from rclpy.task import Future

from gear_hil.contract import messages as itf
from gear_hil.nodes.command_guard import transition_status
from gear_hil.nodes.deadlines import SteppingThread
from gear_hil.nodes.lockstep import PlantInputs
from gear_hil.nodes.runner import lean, run_node, stepping_priority, wait_for_acks
from gear_hil.contract.node_params import PlantNodeParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.telemetry import TimingTelemetry, finish_message
from gear_sim import OUTPUTS, ROW, AirframePlant
from gear_hil.base.gears import GEARS
from gear_sim.emulator import emulator_for, sensed


ACK_WAIT_S = 3.0  # at the end of a run, wait at most this long for every reader's acks


class PlantNode(Node):
    """Publishes strut samples, airframe state and acceleration; consumes valve commands."""

    NODE_NAME = 'plant_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = cfg = declare_params(self, PlantNodeParams)
        self.core = AirframePlant(cfg.plant, cfg.dt_s)
        self.n_steps = int(round(cfg.duration_s / cfg.dt_s))
        self.core.step_index = self.k0 = int(round(cfg.start_time_s / cfg.dt_s))
        self.done = Future()
        self.inputs = PlantInputs(len(GEARS), cfg.dt_s, cfg.command_timeout_s,
                                  cfg.plant.actuator.spool_limit_m, cfg.realtime, self.k0)
        self.gate, self.guard = self.inputs.gate, self.inputs.guard
        self.emulator = emulator_for(cfg.emulator, len(GEARS), hold=not cfg.realtime)
        self.row = np.zeros(ROW)
        self.telemetry = TimingTelemetry(self.cfg.dt_s)
        self.started, self._stepper = False, None
        self._inputs = threading.Lock()  # real time: inputs shared with the stepping thread
        self._msg: dict = {'clock': itf.clock_msg(0)}  # one message per topic, refilled
        pub = itf.publisher_factory(self, self.cfg.realtime)
        self.pub_clock = pub(itf.CLOCK)
        self.pub_strut = [pub(itf.strut_topic(g)) for g in GEARS]
        self.pub_state, self.pub_accel, self.pub_diag = (
            pub(t) for t in (itf.AIRFRAME_STATE, itf.AIRFRAME_ACCEL, itf.DIAGNOSTICS))
        sub = itf.subscription_factory(self, self.cfg.realtime)
        self.sub_runway = sub(itf.RUNWAY, self._on_runway)
        self.sub_valve = [sub(itf.valve_topic(g), lambda m, i=i: self._on_valve(i, m))
                          for i, g in enumerate(GEARS)]
        self.recorder_ready, self._ok_ticks = self.cfg.recorders == 0, 0
        sub(itf.DIAGNOSTICS, self._on_diagnostics)
        self.wait_timer = self.create_timer(0.05, self._wait_for_peers)
        if not cfg.realtime:
            self.create_timer(min(0.1, cfg.controller_timeout_s / 4), self._watch)

    def _on_diagnostics(self, msg) -> None:
        self.recorder_ready |= any((s.name, s.message) == itf.RECORDER_READY for s in msg.status)

    def _k(self, stamp) -> int:
        return itf.step_of(itf.from_stamp(stamp), self.cfg.dt_s)

    def _wait_for_peers(self) -> None:
        def matched(pub, topic, need):
            # A publisher remapped to fault_node's input has one reader, the relay; the
            # recorder's ready status covers the relay's output.
            return pub.get_subscription_count() >= (need if pub.topic_name == topic else 1)
        need = 1 + self.cfg.recorders
        ok = (self.recorder_ready and self.sub_runway.get_publisher_count() >= 1
              and all(s.get_publisher_count() >= 1 for s in self.sub_valve)
              and all(matched(p, itf.strut_topic(g), need)
                      for p, g in zip(self.pub_strut, GEARS))
              and matched(self.pub_clock, itf.CLOCK, need)
              and matched(self.pub_state, itf.AIRFRAME_STATE, self.cfg.recorders))
        # Matching is seen from each side separately: hold on for 10 more checks (0.5 s)
        # so that every writer also knows every reader before step 0.
        self._ok_ticks = self._ok_ticks + 1 if ok else 0
        if self._ok_ticks < 10:
            return
        self.wait_timer.cancel()
        self.get_logger().info(f'peers connected; running {self.n_steps} steps, '
                               f'{"real time" if self.cfg.realtime else "lockstep"}')
        self._t0 = time.perf_counter()
        self.round_trip_s: list[float] = []
        self._publish_sample(self.k0)
        self.started = True
        if self.cfg.realtime:
            raise_stepping = stepping_priority(self.cfg.realtime_priority, self.get_logger())
            self._stepper = SteppingThread(self.cfg.dt_s, self._tick, self.done.done,
                                           self._stepping_failed, name='plant-step',
                                           on_start=raise_stepping)
            self.context.on_shutdown(self._stepper.request_stop)  # Ctrl-C: no tick after
            self._stepper.start()

    def _stepping_failed(self, exc: BaseException) -> None:
        if not self.context.ok():
            return  # shut down (Ctrl-C, SIGTERM) while a step was publishing: not a failure
        self.get_logger().error(f'real-time stepping failed: {exc!r}')
        self._fail()

    def _fail(self) -> None:
        self.exit_code = 1
        if not self.done.done():
            self.done.set_result(False)

    def close(self) -> None:
        """Stop the real-time stepping thread; let readers ack the end (or the ERROR)."""
        # Without the wait, the recorder could miss the last messages still in flight.
        if self._stepper is not None and not self._stepper.stop():
            self.get_logger().warning('the real-time stepping thread did not stop')
        if self.done.done():  # a failed run still delivers its ERROR report
            wait_for_acks(self, [self.pub_diag] if self.done.result() is not True else [
                self.pub_state, self.pub_accel, self.pub_diag, *self.pub_strut,
                self.pub_clock], ACK_WAIT_S)

    def _publish_sample(self, k: int) -> None:
        """Publish /clock and the strut samples of t_k (effort: the force held until t_k)."""
        t_ns = itf.step_time_ns(k, self.cfg.dt_s)
        self._sent = time.perf_counter()
        self.pub_clock.publish(itf.clock_msg(t_ns, out=self._msg.get('clock')))
        s, sd, sent = sensed(self.emulator, *self.core.strut())
        force = self.row[ROW - 3:]
        for i, g in enumerate(GEARS):
            if not sent[i]:
                continue  # a dropout (emulator, real time)
            msg = itf.strut_msg(g, t_ns, s[i], sd[i], force[i], out=self._msg.get(g))
            self.pub_strut[i].publish(msg)
            self._msg[g] = msg

    def _read(self, parse, msg, what: str):
        """Return ``parse(msg)``, or None for a malformed message: counted, the first logged."""
        try:
            return parse(msg)
        except ValueError as exc:
            with self._inputs:
                first = self.inputs.add_malformed()
            if first:  # one line, not one per message; the status counts them all
                self.get_logger().warning(f'malformed message ({exc}): {what}')
            return None

    def _on_runway(self, msg) -> None:
        if (sample := self._read(itf.runway_arrays, msg, 'dropped')) is not None:
            with self._inputs:  # real time: the stepping thread takes from the same inputs
                self.inputs.add_runway(self._k(msg.header.stamp), *sample)
            self._advance()

    def _on_valve(self, i: int, msg) -> None:
        l_cmd = self._read(lambda m: itf.valve_value(GEARS[i], m), msg,
                           'taken as a non-finite command (safe position)')
        k, l_cmd = self._k(msg.header.stamp), math.nan if l_cmd is None else l_cmd
        with self._inputs:
            resumed = self.inputs.add_command(i, k, l_cmd)
        if resumed:
            self.get_logger().info(f'gear {GEARS[i]}: its controller answers again')
        self._advance()

    def _watch(self) -> None:
        """Lockstep: end the run, or make gears passive, if a step waits too long."""
        cfg = self.cfg
        loss = self.inputs.watchdog(
            time.perf_counter() - self._sent, cfg.controller_timeout_s,
            cfg.on_controller_loss == 'passive', GEARS, cfg.dt_s) \
            if self.started and not self.done.done() else None
        if loss is not None:
            self._status(self.gate.next_step, loss[0], error=True)
            if loss[1]:
                self._fail()
            self._advance()

    def _advance(self) -> None:
        while self.started and not self.done.done() and (step := self.inputs.take()):
            self.round_trip_s.append(time.perf_counter() - self._sent)
            self._step(step)

    def _tick(self) -> None:
        if self.done.done():
            return
        self.telemetry.tick(time.perf_counter())
        with self._inputs:  # the executor thread writes them
            step = self.inputs.take_at(self.core.step_index)
        self.telemetry.add_inputs(step.command_age_steps, step.runway_held)
        self._step(step)

    def _step(self, step) -> None:
        k = self.core.step_index
        for tr in step.commands.transitions:  # into or out of the safe position: say so now
            self._status(tr.step, transition_status(tr, GEARS, self.cfg.dt_s))
        self.core.step(step.commands.commands_m, step.elevation_m, step.rate_m_per_s,
                       record=self.row)
        if k + 1 < self.n_steps:
            # The next sample first: the controllers start on it while step k is published.
            self._publish_sample(k + 1)
        if k + 1 == self.n_steps:
            self._diagnose(k + 1)  # before the last airframe messages, so it is recorded
        t_ns = itf.step_time_ns(k, self.cfg.dt_s)
        state, accel = self._msg['airframe'] = itf.airframe_messages(
            t_ns, dict(zip(OUTPUTS, self.core.outputs(self.row).values.tolist())),
            out=self._msg.get('airframe'))
        self.pub_state.publish(state)
        self.pub_accel.publish(accel)
        k += 1
        if k % max(1, int(round(1.0 / self.cfg.dt_s))) == 0 and k < self.n_steps:
            self._diagnose(k)
        if k >= self.n_steps:
            self.get_logger().info(finish_message(
                k - self.k0, time.perf_counter() - self._t0,
                None if self.cfg.realtime else self.round_trip_s))
            self.done.set_result(True)

    def _diagnose(self, k: int) -> None:
        self.get_logger().info(f'progress {k}/{self.n_steps}')
        if self.cfg.realtime:
            self.telemetry.overrun_steps = self._stepper.deadlines.overrun_steps
        self._status(k, self.inputs.status(GEARS, {'step': k, 'steps_total': self.n_steps},
                                           self.telemetry.summary() if self.cfg.realtime else {}))

    def _status(self, k: int, status, error: bool = False) -> None:
        if status.log and error:  # rclpy: one severity per call site
            self.get_logger().error(status.log)
        elif status.log:
            self.get_logger().warning(status.log)
        self.pub_diag.publish(itf.diagnostics_msg(itf.step_time_ns(k, self.cfg.dt_s),
                              self.NODE_NAME, status.level, status.message, status.values))


def main(args=None):
    """Entry point of plant_node."""
    raise SystemExit(run_node(PlantNode, args))


if __name__ == '__main__':
    main()

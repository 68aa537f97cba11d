"""plant_node: the airframe plant over DDS (a thin shell over gear_sim.AirframePlant).

Lockstep (default): the time master. It publishes /clock and the strut samples of t_k and
advances only when it holds the runway excitation and all three valve commands for t_k.
Real time: it steps on the wall clock at 1/dt, applying the latest commands (zero-order
hold), and reports timing telemetry on /diagnostics.
"""

from __future__ import annotations

import threading
import time

import numpy as np
from rclpy.node import Node
from rclpy.task import Future

from gear_hil import interfaces as itf
from gear_hil.deadlines import SteppingThread
from gear_hil.lockstep import StepGate
from gear_hil.node_util import lean, realtime_priority, run_node, wait_for_acks
from gear_hil.node_params import PlantNodeParams
from gear_hil.ros_params import declare_params
from gear_hil.telemetry import TimingTelemetry
from gear_sim import GEARS, OUTPUTS, ROW, AirframePlant


ACK_WAIT_S = 3.0  # at the end of a run, wait at most this long for every reader's acks


class PlantNode(Node):
    """Publishes strut samples, airframe state and acceleration; consumes valve commands."""

    NODE_NAME = 'plant_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = declare_params(self, PlantNodeParams)
        self.core = AirframePlant(self.cfg.plant, self.cfg.dt_s)
        self.n_steps = int(round(self.cfg.duration_s / self.cfg.dt_s))
        self.done = Future()
        self.gate = StepGate(len(GEARS))
        self.row = np.zeros(ROW)
        self.latest_cmd = np.zeros(3)
        self.latest_cmd_step = np.full(3, -1)
        self.telemetry = TimingTelemetry(self.cfg.dt_s)
        self.started = False
        self._inputs = threading.Lock()  # real time: inputs shared with the stepping thread
        self._stepper: SteppingThread | None = None
        self._last_tick = None
        self._prev_runway = (np.zeros(3), np.zeros(3))
        self._msg: dict = {'clock': itf.clock_msg(0)}  # one message per topic, refilled
        pub = itf.publisher_factory(self, self.cfg.realtime)
        self.pub_clock = pub(itf.CLOCK)
        self.pub_strut = [pub(itf.strut_topic(g)) for g in GEARS]
        self.pub_state = pub(itf.AIRFRAME_STATE)
        self.pub_accel = pub(itf.AIRFRAME_ACCEL)
        self.pub_diag = pub(itf.DIAGNOSTICS)
        sub = itf.subscription_factory(self, self.cfg.realtime)
        self.sub_runway = sub(itf.RUNWAY, self._on_runway)
        self.sub_valve = [sub(itf.valve_topic(g), lambda m, i=i: self._on_valve(i, m))
                          for i, g in enumerate(GEARS)]
        self.recorder_ready = self.cfg.recorders == 0
        self._ok_ticks = 0
        sub(itf.DIAGNOSTICS, self._on_diagnostics)
        self.wait_timer = self.create_timer(0.05, self._wait_for_peers)

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if (status.name, status.message) == itf.RECORDER_READY:
                self.recorder_ready = True

    def _k(self, stamp) -> int:
        return itf.step_of(itf.from_stamp(stamp), self.cfg.dt_s)

    def _wait_for_peers(self) -> None:
        need = 1 + self.cfg.recorders
        ok = (self.recorder_ready and self.sub_runway.get_publisher_count() >= 1
              and all(s.get_publisher_count() >= 1 for s in self.sub_valve)
              and all(p.get_subscription_count() >= need for p in self.pub_strut)
              and self.pub_clock.get_subscription_count() >= need
              and self.pub_state.get_subscription_count() >= self.cfg.recorders)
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
        self._publish_sample(0)
        self.started = True
        if self.cfg.realtime:
            prio = self.cfg.realtime_priority
            refused = realtime_priority(prio) if prio else None
            if refused:
                self.get_logger().warning(f'no real-time scheduling ({refused}); expect jitter')
            elif prio:
                self.get_logger().info(f'every thread at SCHED_FIFO priority {prio}')
            self._stepper = SteppingThread(self.cfg.dt_s, self._tick, self.done.done,
                                           self._stepping_failed, name='plant-step')
            self.context.on_shutdown(self._stepper.request_stop)  # Ctrl-C: no tick after
            self._stepper.start()

    def _stepping_failed(self, exc: BaseException) -> None:
        if not self.context.ok():
            return  # shut down (Ctrl-C, SIGTERM) while a step was publishing: not a failure
        self.get_logger().error(f'real-time stepping failed: {exc!r}')
        self.exit_code = 1
        if not self.done.done():
            self.done.set_result(False)

    def close(self) -> None:
        """Stop the real-time stepping thread; after a full run, let readers ack the end.

        The plant exits on its own after its last step; without the wait, the recorder
        could miss the last messages still in flight when the writers are destroyed.
        """
        if self._stepper is not None and not self._stepper.stop():
            self.get_logger().warning('the real-time stepping thread did not stop')
        if self.done.done() and self.done.result() is True:
            wait_for_acks(self, [self.pub_state, self.pub_accel, self.pub_diag,
                                 *self.pub_strut, self.pub_clock], ACK_WAIT_S)

    def _publish_sample(self, k: int) -> None:
        """Publish /clock and the strut samples of t_k (effort: the force held until t_k)."""
        t_ns = itf.step_time_ns(k, self.cfg.dt_s)
        self._sent = time.perf_counter()
        self.pub_clock.publish(itf.clock_msg(t_ns, out=self._msg.get('clock')))
        s, sd = self.core.strut()
        force = self.row[ROW - 3:]
        for i, g in enumerate(GEARS):
            msg = itf.strut_msg(g, t_ns, s[i], sd[i], force[i], out=self._msg.get(g))
            self.pub_strut[i].publish(msg)
            self._msg[g] = msg

    def _on_runway(self, msg) -> None:
        k, (elevation, rate) = self._k(msg.header.stamp), itf.runway_arrays(msg)
        with self._inputs:  # real time: the stepping thread pops from the same gate
            self.gate.add_runway(k, elevation, rate)
        self._advance()

    def _on_valve(self, i: int, msg) -> None:
        k = self._k(msg.header.stamp)
        l_cmd = itf.valve_value(GEARS[i], msg)
        if self.cfg.realtime:
            with self._inputs:
                if k > self.latest_cmd_step[i]:
                    self.latest_cmd[i], self.latest_cmd_step[i] = l_cmd, k
            return
        self.gate.add_command(i, k, l_cmd)
        self._advance()

    def _advance(self) -> None:
        while self.started and not self.cfg.realtime and self.gate.ready() \
                and not self.done.done():
            elevation, rate, cmd = self.gate.take()
            self.round_trip_s.append(time.perf_counter() - self._sent)
            self._step(cmd, elevation, rate)

    def _tick(self) -> None:
        if self.done.done():
            return
        now = time.perf_counter()
        if self._last_tick is not None:
            self.telemetry.add_period(now - self._last_tick)
        self._last_tick = now
        k = self.core.step_index
        with self._inputs:  # the executor thread writes both
            age = k - int(self.latest_cmd_step.min())
            cmd = self.latest_cmd.copy()
            sample = self.gate.pop_runway(k)
        self.telemetry.add_command_age(age)
        if sample is None:
            self.telemetry.stale_runway += 1
            sample = self._prev_runway
        self._prev_runway = sample
        self._step(cmd, *sample)

    def _step(self, cmd, elevation, rate) -> None:
        k = self.core.step_index
        self.core.step(cmd, elevation, rate, record=self.row)
        if k + 1 < self.n_steps:
            # The next sample first: the controllers start on it while step k is published.
            self._publish_sample(k + 1)
        if k + 1 == self.n_steps:
            self._diagnose(k + 1)  # before the last airframe messages, so it is recorded
        t_ns = itf.step_time_ns(k, self.cfg.dt_s)
        state, accel = itf.airframe_messages(
            t_ns, dict(zip(OUTPUTS, self.core.outputs(self.row).values.tolist())),
            out=self._msg.get('airframe'))
        self._msg['airframe'] = (state, accel)
        self.pub_state.publish(state)
        self.pub_accel.publish(accel)
        k += 1
        if k % max(1, int(round(1.0 / self.cfg.dt_s))) == 0 and k < self.n_steps:
            self._diagnose(k)
        if k >= self.n_steps:
            wall = time.perf_counter() - self._t0
            if self.cfg.realtime:
                self.get_logger().info(f'finished {k} steps in {wall:.3f} s (real time)')
            else:
                rt = np.percentile(self.round_trip_s, [50, 99]) * 1e6
                self.get_logger().info(f'finished {k} steps in {wall:.3f} s ({k / wall:.0f} '
                                       f'steps/s; round trip p50 {rt[0]:.0f} us, '
                                       f'p99 {rt[1]:.0f} us)')
            self.done.set_result(True)

    def _diagnose(self, k: int) -> None:
        self.get_logger().info(f'progress {k}/{self.n_steps}')
        values = {'step': k, 'steps_total': self.n_steps, 'duplicates': self.gate.duplicates,
                  'stale': self.gate.stale}
        level = itf.OK
        if self.cfg.realtime:
            self.telemetry.overrun_steps = self._stepper.deadlines.overrun_steps
            timing = self.telemetry.summary()
            values.update({key: f'{v:.6g}' for key, v in timing.items()})
            level = itf.WARN if timing['late_steps'] else itf.OK
        self.pub_diag.publish(itf.diagnostics_msg(itf.step_time_ns(k, self.cfg.dt_s),
                                                  self.NODE_NAME, level, 'running', values))


def main(args=None):
    """Entry point of plant_node."""
    raise SystemExit(run_node(PlantNode, args))


if __name__ == '__main__':
    main()

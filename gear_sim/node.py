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

"""plant_node: the airframe plant over DDS (a thin shell over gear_sim.AirframePlant).

Lockstep (default): the time master. It publishes /clock and the strut samples of t_k and
advances only when it holds the runway excitation and all three valve commands for t_k.
Real time: it steps on the wall clock at 1/dt, applying the latest commands (zero-order
hold). With ``publish_imu`` each strut sample comes with its gear's IMU sample (contract
v1.1). The run itself is gear_hil.nodes.plant_loop.PlantLoop (pure). Safety
(gear_hil.nodes.lockstep.PlantInputs), emulator (gear_sim.emulator): see
docs/interfaces.md, "Plant-side safety" and "Hardware emulator".
"""

from __future__ import annotations

import time

from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.contract.node_params import PlantNodeParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.peers import PeerGate
from gear_hil.nodes.plant_loop import PlantLoop
from gear_hil.nodes.runner import lean, run_node, stepping_priority, wait_for_acks
from rclpy.node import Node
from rclpy.task import Future

ACK_WAIT_S = 3.0  # at the end of a run, wait at most this long for every reader's acks


class PlantNode(Node):
    """Publishes strut samples, airframe state and acceleration; consumes valve commands."""

    NODE_NAME = 'plant_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = cfg = declare_params(self, PlantNodeParams)
        self.done, self._stepper = Future(), None
        self.loop = PlantLoop(cfg, self, self.get_logger(), self.done, time.perf_counter)
        # Matching is seen from each side separately: 0.5 s more before step 0 (all matched).
        self.peers = peers = PeerGate(self, hold_s=0.5, on_ready=self._start)
        pub = itf.publisher_factory(self, cfg.realtime)

        def readers(topic, need):
            # A publisher remapped to fault_node's input has one reader, the relay; the
            # recorder's ready status covers the relay's output.
            p = pub(topic, matched=peers.matched(topic))
            peers.require(topic, need if p.topic_name == topic else 1)
            return p
        others = cfg.recorders + cfg.viewers  # a viewer's reader must not stand in for a node's
        self.pub_clock = readers(itf.CLOCK, 1 + others)
        self.pub_strut = [readers(itf.strut_topic(g), 1 + others) for g in GEARS]
        self.pub_imu = [readers(itf.imu_topic(g), 1 + others) for g in GEARS
                        if cfg.publish_imu]  # contract v1.1, only when asked
        self.pub_state = readers(itf.AIRFRAME_STATE, others)
        self.pub_accel, self.pub_diag = (pub(t) for t in (itf.AIRFRAME_ACCEL, itf.DIAGNOSTICS))
        sub = itf.subscription_factory(self, cfg.realtime, raw=True)
        self.sub_runway = sub(itf.RUNWAY, self._on_runway, matched=peers.matched(itf.RUNWAY))
        self.sub_valve = [sub(itf.valve_topic(g), lambda m, i=i: self._on_valve(i, m),
                              matched=peers.matched(itf.valve_topic(g)))
                          for i, g in enumerate(GEARS)]
        peers.require(itf.RECORDER_READY, int(cfg.recorders > 0))
        itf.subscription_factory(self, cfg.realtime)(itf.DIAGNOSTICS, self._on_diagnostics)
        if not cfg.realtime:
            self.create_timer(min(0.1, cfg.controller_timeout_s / 4), self.loop.watch)

    def _on_diagnostics(self, msg) -> None:
        if any((itf.task_of(s.name), s.message) == itf.RECORDER_READY for s in msg.status):
            self.peers.update(itf.RECORDER_READY, 1)

    def _start(self) -> None:
        if self.loop.started:
            return
        self.loop.start()
        if self.cfg.realtime:
            raise_stepping = stepping_priority(self.cfg.realtime_priority, self.get_logger())
            self._stepper = self.loop.stepping_thread(self._stepping_failed, raise_stepping)
            self.context.on_shutdown(self._stepper.request_stop)  # Ctrl-C: no tick after
            self._stepper.start()

    def _stepping_failed(self, exc: BaseException) -> None:
        if not self.context.ok():
            return  # shut down (Ctrl-C, SIGTERM) while a step was publishing: not a failure
        self.get_logger().error(f'real-time stepping failed: {exc!r}')
        self.fail()

    def close(self) -> None:
        """Stop the real-time stepping thread; let readers ack the end (or the ERROR)."""
        # Without the wait, the recorder could miss the last messages still in flight.
        if self._stepper is not None and not self._stepper.stop():
            self.get_logger().warning('the real-time stepping thread did not stop')
        if self.done.done():  # a failed run still delivers its ERROR report
            wait_for_acks(self, [self.pub_diag] if self.done.result() is not True else [
                self.pub_state, self.pub_accel, self.pub_diag, *self.pub_strut,
                *self.pub_imu, self.pub_clock], ACK_WAIT_S)

    def _on_runway(self, data: bytes) -> None:
        if (got := self.loop.read(itf.RAW[itf.RUNWAY].decode, data, 'dropped')) is not None:
            self.loop.add_runway(got[0], (got[1][:3], got[1][3:]))

    def _on_valve(self, i: int, data: bytes) -> None:
        try:
            t_ns, (l_cmd,) = itf.RAW[itf.valve_topic(GEARS[i])].decode(data)
        except itf.BadSample as bad:  # wrong names or lengths: a non-finite command
            self.loop.malformed(bad, 'dropped' if bad.stamp_ns is None else
                                'taken as a non-finite command (safe position)')
            if (t_ns := bad.stamp_ns) is None:
                return
            l_cmd = None
        self.loop.add_command(i, t_ns, l_cmd)

    # The loop's outbox (gear_hil.nodes.plant_loop.Outbox), in raw CDR (itf.RawTopic).
    def sample(self, k: int, struts) -> None:
        t_ns = itf.step_time_ns(k, self.cfg.dt_s)
        self.pub_clock.publish(itf.RAW[itf.CLOCK].encode(t_ns))
        for i, s, sd, force, a in struts:
            if a is not None:  # the IMU first: its controller answers on the strut sample
                self.pub_imu[i].publish(itf.RAW[itf.imu_topic(GEARS[i])].encode(t_ns, (a,)))
            self.pub_strut[i].publish(itf.RAW[itf.strut_topic(GEARS[i])].encode(
                t_ns, (s, sd, force)))

    def airframe(self, k: int, signals: dict) -> None:
        state, accel = itf.airframe_raw(itf.step_time_ns(k, self.cfg.dt_s), signals)
        self.pub_state.publish(state)
        self.pub_accel.publish(accel)

    def status(self, k: int, status) -> None:
        self.pub_diag.publish(itf.diagnostics_msg(
            itf.step_time_ns(k, self.cfg.dt_s), itf.status_name(self.get_name(), itf.PLANT_TASK),
            status.level, status.message, status.values, itf.PLANT_HARDWARE))

    def fail(self) -> None:
        self.exit_code = 1
        if not self.done.done():
            self.done.set_result(False)


def main(args=None):
    """Entry point of plant_node."""
    raise SystemExit(run_node(PlantNode, args))


if __name__ == '__main__':
    main()

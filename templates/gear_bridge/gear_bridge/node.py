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

"""gear_bridge: the rig's hardware bridge, a managed (lifecycle) node.

As a ros2_control hardware component, it does nothing until told: ``configure`` opens the
hardware (``Driver.open``) and creates the contract's publishers and subscriptions,
``activate`` enables the valves and starts the real-time steps (absolute deadlines, one
step per ``dt_s``; after a pause the stamps go on from the clock, not from the last step),
``deactivate`` stops them, puts the valves at the safe position and switches the valve
drive off, as do ``on_error``, ``shutdown`` and any exit (Ctrl-C, SIGTERM, a driver
failure). ``configure`` fails until the ``driver`` parameter names a driver. Drive the
transitions with ``ros2 lifecycle set /gear_bridge configure`` (then ``activate``), a
launch file's lifecycle events, or ``gear-hil conformance --lifecycle gear_bridge``.
The step itself and its safety duties are :class:`gear_bridge.core.BridgeCore`.
"""

from __future__ import annotations

import time

from gear_bridge.core import BridgeCore
from gear_bridge.driver import Driver, make_driver
from gear_bridge.params import BridgeParams
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.deadlines import SteppingThread
from gear_hil.nodes.runner import lean, run_node, stepping_priority
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.task import Future


class BridgeNode(LifecycleNode):
    """Publishes the rig's samples, applies the guarded valve commands, reports."""

    NODE_NAME = 'gear_bridge'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = declare_params(self, BridgeParams)
        self.driver: Driver | None = None  # made on configure, dropped on cleanup
        self.status_name = itf.status_name(self.get_name(), itf.PLANT_TASK)
        self.hardware_id = self.cfg.hardware_id or f'{self.cfg.driver} rig'
        self.done, self.exit_code = Future(), 0
        self.core, self.stepper, self.pubs, self.subs = None, None, {}, []
        self._anchor_s = None  # when step 0 was due (perf_counter, s): stamps follow it

    # Lifecycle transitions (rclpy.lifecycle): SUCCESS moves on, FAILURE stays.
    def on_configure(self, state) -> TransitionCallbackReturn:
        if not self.cfg.driver:  # no silent default: a rig must never run the fake one
            self.get_logger().error('configure: no driver named: set the driver parameter '
                                    '(-p driver:=<name>, gear_bridge.driver.DRIVERS)')
            return TransitionCallbackReturn.FAILURE
        try:
            self.driver = make_driver(self.cfg.driver, self.cfg.dt_s)
            self.driver.open()
        except Exception as exc:  # noqa: BLE001 - the rig's error, reported, not raised
            self.get_logger().error(f'configure: cannot open the hardware: {exc}')
            self._stop_driver()
            self.driver = None
            return TransitionCallbackReturn.FAILURE
        self.core = BridgeCore(self.cfg, self.driver, self)
        pub = itf.publisher_factory(self, True)
        topics = [itf.CLOCK, *map(itf.strut_topic, GEARS), itf.AIRFRAME_STATE,
                  itf.AIRFRAME_ACCEL, itf.DIAGNOSTICS]
        topics += list(map(itf.imu_topic, GEARS)) if self.cfg.publish_imu else []
        self.pubs = {t: pub(t) for t in topics}
        sub = itf.subscription_factory(self, True, raw=True)
        self.subs = [sub(itf.valve_topic(g), lambda m, i=i: self._on_valve(i, m))
                     for i, g in enumerate(GEARS)]
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        self.driver.enable()
        # A rig's loop runs under SCHED_FIFO (as gear_hil's plant_node): every thread, the
        # stepping thread one above; refused (no privilege), one warning and normal scheduling.
        raise_stepping = stepping_priority(self.cfg.realtime_priority, self.get_logger())
        self.stepper = SteppingThread(self.cfg.dt_s, self.core.step, self.done.done,
                                      self._failed, clock=time.perf_counter, name='bridge',
                                      on_start=raise_stepping)
        due_s = self.stepper.deadlines.start_s  # of its first step
        if self._anchor_s is None:
            self._anchor_s = due_s - self.core.k * self.cfg.dt_s
        self.core.resume(round((due_s - self._anchor_s) / self.cfg.dt_s))
        self.stepper.start()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        self._safe()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        self._release()
        if not self.done.done():
            self.done.set_result(True)
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state) -> TransitionCallbackReturn:
        self._release()  # then unconfigured: configure may open the hardware again
        return TransitionCallbackReturn.SUCCESS

    def _safe(self) -> None:
        """Stop the steps, then the safe position, then the drive off (no write after it)."""
        if self.stepper is not None and not self.stepper.stop():
            self.get_logger().error('the stepping thread did not stop')
        self.stepper = None
        self._stop_driver()

    def _stop_driver(self) -> None:
        if self.driver is not None:
            self.driver.safe()
            self.driver.disable()

    def _release(self) -> None:
        self._safe()
        if self.driver is not None:
            self.driver.close()
        self.driver = None
        for p in self.pubs.values():
            self.destroy_publisher(p)
        for s in self.subs:
            self.destroy_subscription(s)
        self.core, self.pubs, self.subs = None, {}, []

    def _failed(self, exc: BaseException) -> None:
        self._stop_driver()  # first: the stepping thread has ended, nothing writes after
        if self.context.ok():
            self.get_logger().error(f'stepping failed, valves at the safe position: {exc!r}')
            self.exit_code = 1
            self.done.set_result(False)

    def close(self) -> None:
        """At any exit (run_node calls it): the safe position, then release the hardware."""
        self._safe()
        if self.driver is not None:
            self.driver.close()

    def _on_valve(self, i: int, data: bytes) -> None:
        try:
            t_ns, (spool_m,) = itf.RAW[itf.valve_topic(GEARS[i])].decode(data)
        except itf.BadSample as bad:  # wrong names or lengths: a non-finite command
            if bad.stamp_ns is None:
                return
            t_ns, spool_m = bad.stamp_ns, None
        if self.core is not None:
            self.core.command(i, t_ns, spool_m)

    # The core's outbox (gear_bridge.core.Outbox), in raw CDR (gear_hil's contract codec).
    def sample(self, k: int, s) -> None:
        t_ns = itf.step_time_ns(k, self.cfg.dt_s)
        for i, g in enumerate(GEARS):  # the IMU first: its controller answers on the strut
            if self.cfg.publish_imu:
                self.pubs[itf.imu_topic(g)].publish(itf.RAW[itf.imu_topic(g)].encode(
                    t_ns, (s.attachment_accel_m_per_s2[i],)))
        self.pubs[itf.CLOCK].publish(itf.RAW[itf.CLOCK].encode(t_ns))
        for i, g in enumerate(GEARS):
            self.pubs[itf.strut_topic(g)].publish(itf.RAW[itf.strut_topic(g)].encode(
                t_ns, (s.travel_m[i], s.velocity_m_per_s[i], s.force_n[i])))
        self.pubs[itf.AIRFRAME_STATE].publish(itf.RAW[itf.AIRFRAME_STATE].encode(
            t_ns, (*s.airframe_position, *s.airframe_velocity)))
        self.pubs[itf.AIRFRAME_ACCEL].publish(itf.RAW[itf.AIRFRAME_ACCEL].encode(t_ns, (
            0.0, 0.0, s.bounce_accel_m_per_s2, s.roll_accel_rad_per_s2,
            s.pitch_accel_rad_per_s2, 0.0)))

    def status(self, k: int, status) -> None:
        self.pubs[itf.DIAGNOSTICS].publish(itf.diagnostics_msg(
            itf.step_time_ns(k, self.cfg.dt_s), self.status_name, status.level,
            status.message, status.values, self.hardware_id))


def main(args=None):
    """Entry point of the bridge (``ros2 run gear_bridge bridge``)."""
    raise SystemExit(run_node(BridgeNode, args))


if __name__ == '__main__':
    main()

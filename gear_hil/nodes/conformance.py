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

"""The kit's node of ``gear-hil conformance`` (a thin shell over gear_hil.stack.conformance).

The pid_nodes publish on ``/conformance/gear/<gear>/valve_cmd`` (remapped); the kit relays
each command to ``/gear/<gear>/valve_cmd``, except for the tested gear, where it follows the
plan (valve steps, then no command for a window). It records every plant topic and writes
the record to ``output_path`` (created, never overwritten) when it stops: at the end of the
plan, after a startup or stall timeout (``stop_reason``), or on SIGINT. Raw CDR in, the
commands' bytes relayed, SCHED_FIFO: it keeps up at 500 Hz. With ``lifecycle_node`` it
first configures and activates a managed plant (gear_hil.nodes.lifecycle).
"""

from __future__ import annotations

import math
import os
import time

from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.contract.node_params import ConformanceNodeParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.lifecycle import LifecycleDriver
from gear_hil.nodes.peers import PeerGate
from gear_hil.nodes.runner import fifo_or_warn, lean, run_node
from gear_hil.stack.conformance import (Collector, kit_valve_topic, PLANT_TOPICS,
                                        stop_reason, write_record)
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState


class ConformanceNode(Node):
    """Relays, overrides and withholds valve commands; records the plant's topics."""

    NODE_NAME = 'conformance'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = declare_params(self, ConformanceNodeParams)
        if self.cfg.output_path and os.path.lexists(self.cfg.output_path):
            raise ParameterError('output_path', f'{self.cfg.output_path} exists; the record '
                                 'never overwrites a file, choose a new path')
        self.plan = self.cfg.plan
        self.rec = Collector(self.plan, ready=False)  # _watch: once the loop is closed
        self.done = Future()
        self.notes: list[str] = []
        self._start, self._last_sample = time.monotonic(), None
        self.peers = PeerGate()  # the loop: the plant reads each gear, each pid writes
        pub = itf.publisher_factory(self, True)
        self.pub_valve = {g: pub(itf.valve_topic(g), matched=self.peers.matched(g))
                          for g in itf.GEARS}
        # Raw CDR (itf.RAW), no message objects: the kit keeps up at the stack's 500 Hz.
        sub = itf.subscription_factory(self, True, raw=True)
        self.sub_cmd = []
        for g in itf.GEARS:
            sub(itf.strut_topic(g), lambda m, g=g: self._on_strut(g, m))
            self.sub_cmd.append(self.create_subscription(
                JointState, kit_valve_topic(g), lambda m, g=g: self._on_command(g, m),
                itf.REALTIME_QOS, raw=True,
                event_callbacks=self.peers.subscription_events(kit_valve_topic(g))))
        for g in itf.GEARS:  # contract v1.1, optional: kept as z, the specific force
            sub(itf.imu_topic(g), lambda m, g=g: self._add(
                itf.imu_topic(g), m, lambda v: (itf.imu_specific_force(v[0]),)))
        sub(itf.CLOCK, lambda m: self._add(itf.CLOCK, m))
        sub(itf.AIRFRAME_STATE, lambda m: self._add(itf.AIRFRAME_STATE, m))
        sub(itf.AIRFRAME_ACCEL, lambda m: self._add(  # linear.z, angular.y, angular.x
            itf.AIRFRAME_ACCEL, m, lambda v: (v[2], v[4], v[3])))
        itf.subscription_factory(self, True)(itf.DIAGNOSTICS, self._on_diagnostics)
        # A managed plant: configure, then activate it (as ``ros2 lifecycle set`` does).
        self.lifecycle = self.cfg.lifecycle_node and LifecycleDriver(
            self, self.cfg.lifecycle_node, self._stop)
        self.create_timer(0.5, self._watch)
        if self.cfg.realtime_priority:  # it is one hop of the loop, as the controllers are
            fifo_or_warn(self.cfg.realtime_priority, self.get_logger())

    def _add(self, topic: str, data: bytes, pick=None):
        """Record one raw message; return its stamp (None: no message) and its values."""
        # (rclpy's EventsExecutor cannot pass MessageInfo: the time the callback runs.)
        wall_ns = time.monotonic_ns()
        t_ns, values = itf.raw_or_none(topic, data)  # malformed: counted, not kept
        values = values if pick is None or values is None else pick(values)
        self.rec.add(topic, t_ns or 0, wall_ns, values)
        return t_ns, values

    def _on_strut(self, gear: str, data: bytes) -> None:
        t_ns, values = self._add(itf.strut_topic(gear), data)
        if gear != self.plan.gear or values is None:
            return
        self._last_sample = time.monotonic()
        t = self.rec.plant_time(t_ns)
        cmd = None if t is None else self.plan.command(t)  # None: before the plan
        if cmd is not None and not math.isnan(cmd):  # the kit's valve step answers it
            self.pub_valve[gear].publish(itf.RAW[itf.valve_topic(gear)].encode(t_ns, (cmd,)))
        if self.rec.finished and not self.done.done():
            self.done.set_result(True)

    def _on_command(self, gear: str, data: bytes) -> None:
        if gear == self.plan.gear:
            t_ns = itf.raw_or_none(itf.valve_topic(gear), data)[0]  # malformed: relayed
            t = None if t_ns is None else self.rec.plant_time(t_ns)
            if t is not None and self.plan.command(t) is not None:
                return  # overridden or withheld
        self.pub_valve[gear].publish(data)

    def _on_diagnostics(self, msg) -> None:
        for s in msg.status:
            self.rec.add_diagnostic(itf.from_stamp(msg.header.stamp), s.name,
                                    int.from_bytes(s.level, 'little'), s.message)

    def _watch(self) -> None:
        if not self.rec.ready:  # the plant hears the kit, every controller talks to it
            self.rec.ready = self.peers.ready()
        for topic in PLANT_TOPICS:
            self.rec.add_publishers(topic, [
                (i.node_name, i.topic_type) for i in self.get_publishers_info_by_topic(topic)
                if i.node_name != self.get_name()])
        now = time.monotonic()
        note = stop_reason(self.plan, self.cfg.startup_timeout_s, now - self._start,
                           None if self._last_sample is None else now - self._last_sample,
                           self.rec.ready, [g for g in self.pub_valve
                                            if g in self.peers.missing()], self.rec.last_t_s)
        if note is not None:
            self._stop(note)

    def _stop(self, note: str) -> None:
        if not self.done.done():
            note = self.lifecycle.explain(note) if self.lifecycle else note
            self.get_logger().warning(note)
            self.notes.append(note)
            self.done.set_result(False)

    def close(self) -> bool:
        """Write the record (also after Ctrl-C; ``write_record``); True when written."""
        path = self.cfg.output_path
        if not path:
            return False
        error = write_record(path, self.rec.collected(tuple(self.notes)))
        if error is not None:
            self.get_logger().error(error)
        return error is None


def main(args=None):
    """Entry point of the conformance kit node."""
    raise SystemExit(run_node(ConformanceNode, args))


if __name__ == '__main__':
    main()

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

It sits between the real controllers and the plant under test: the pid_nodes publish on
``/conformance/gear/<gear>/valve_cmd`` (remapped), the kit relays each command to
``/gear/<gear>/valve_cmd``, except for the tested gear, where it follows the plan (valve
steps, then no command at all for a window). It records every plant topic
(:class:`gear_hil.stack.conformance.Collector`) and writes the record (``numpy.savez``) to
``output_path`` when it stops: at the end of the plan, after a startup or stall timeout, or
on SIGINT. ``output_path`` is created, never overwritten: an existing file is refused at
startup, and one that appears meanwhile is kept as it is (the record is not written).
"""

from __future__ import annotations

import math
import os
import time

from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.contract.node_params import ConformanceNodeParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.peers import PeerGate
from gear_hil.nodes.runner import lean, run_node
from gear_hil.stack.conformance import Collector, kit_valve_topic, PLANT_TOPICS
import numpy as np
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState

STALL_S = 5.0  # wall seconds without a tested-gear sample, once started: stop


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
        self._start = time.monotonic()
        self._last_sample = None
        self.peers = PeerGate()  # the loop: the plant reads each gear, each pid writes
        pub = itf.publisher_factory(self, True)
        self.pub_valve = {g: pub(itf.valve_topic(g), matched=self.peers.matched(g))
                          for g in itf.GEARS}
        sub = itf.subscription_factory(self, True)
        self.sub_cmd = []
        for g in itf.GEARS:
            sub(itf.strut_topic(g), lambda m, g=g: self._on_strut(g, m))
            self.sub_cmd.append(self.create_subscription(
                JointState, kit_valve_topic(g), lambda m, g=g: self._on_command(g, m),
                itf.REALTIME_QOS,
                event_callbacks=self.peers.subscription_events(kit_valve_topic(g))))
        sub(itf.CLOCK, lambda m: self._add(itf.CLOCK, m.clock, ()))
        sub(itf.AIRFRAME_STATE, self._on_state)
        sub(itf.AIRFRAME_ACCEL, self._on_accel)
        sub(itf.DIAGNOSTICS, self._on_diagnostics)
        self.create_timer(0.5, self._watch)

    def _add(self, topic: str, stamp, values) -> None:
        # (rclpy's EventsExecutor cannot pass MessageInfo: the time the callback runs.)
        self.rec.add(topic, itf.from_stamp(stamp), time.monotonic_ns(), values)

    def _on_strut(self, gear: str, msg) -> None:
        try:
            values = itf.strut_values(gear, msg)
        except ValueError:
            values = None
        self._add(itf.strut_topic(gear), msg.header.stamp, values)
        if gear != self.plan.gear or values is None:
            return
        self._last_sample = time.monotonic()
        t = self.rec.plant_time(itf.from_stamp(msg.header.stamp))
        cmd = None if t is None else self.plan.command(t)  # None: before the plan
        if cmd is not None and not math.isnan(cmd):  # the kit's valve step answers it
            self.pub_valve[gear].publish(itf.valve_msg(gear, itf.from_stamp(msg.header.stamp),
                                                       cmd))
        if self.rec.finished and not self.done.done():
            self.done.set_result(True)

    def _on_command(self, gear: str, msg) -> None:
        if gear == self.plan.gear:
            t = self.rec.plant_time(itf.from_stamp(msg.header.stamp))
            if t is not None and self.plan.command(t) is not None:
                return  # overridden or withheld
        self.pub_valve[gear].publish(msg)

    def _on_state(self, msg) -> None:
        ok = (list(msg.name) == itf.AIRFRAME_JOINTS and len(msg.position) == 6
              and len(msg.velocity) == 6)
        self._add(itf.AIRFRAME_STATE, msg.header.stamp,
                  (*msg.position, *msg.velocity) if ok else None)

    def _on_accel(self, msg) -> None:
        a = msg.accel
        self._add(itf.AIRFRAME_ACCEL, msg.header.stamp,
                  (a.linear.z, a.angular.y, a.angular.x)
                  if msg.header.frame_id == 'fuselage_cg' else None)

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
        late = now - self._start > self.cfg.startup_timeout_s
        if self._last_sample is None and late:
            self._stop(f'no sample on {itf.strut_topic(self.plan.gear)} within '
                       f'{self.cfg.startup_timeout_s:g} s')
        elif not self.rec.ready and late:
            deaf = [g for g in self.pub_valve if g in self.peers.missing()]
            self._stop(f'loop not closed within {self.cfg.startup_timeout_s:g} s: '
                       + (f'nobody subscribes to {", ".join(map(itf.valve_topic, deaf))}'
                          if deaf else 'a controller does not publish'))
        elif self._last_sample is not None and now - self._last_sample > STALL_S:
            self._stop(f'{itf.strut_topic(self.plan.gear)} stopped for {STALL_S:g} s at '
                       f'{self.rec.last_t_s:.2f} s of plant time')

    def _stop(self, note: str) -> None:
        if not self.done.done():
            self.get_logger().warning(note)
            self.notes.append(note)
            self.done.set_result(False)

    def close(self) -> bool:
        """Write the record (also after Ctrl-C): the launcher checks it.

        The file is created (mode ``xb``): one that exists already is left alone, and any
        error is logged in one line. Returns True when the record was written.
        """
        path = self.cfg.output_path
        if not path:
            return False
        arrays = self.rec.collected(tuple(self.notes)).to_arrays()
        try:
            with open(path, 'xb') as fh:
                try:
                    np.savez(fh, **arrays)
                except BaseException:
                    os.unlink(path)  # no half-written record is left behind
                    raise
        except FileExistsError:
            self.get_logger().error(f'{path} exists; the record never overwrites a file, '
                                    'it was not written')
            return False
        except OSError as exc:
            self.get_logger().error(f'cannot write the record to {path}: '
                                    f'{exc.strerror or exc}')
            return False
        return True


def main(args=None):
    """Entry point of the conformance kit node."""
    raise SystemExit(run_node(ConformanceNode, args))


if __name__ == '__main__':
    main()

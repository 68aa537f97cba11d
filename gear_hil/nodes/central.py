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

"""central_controller_node: one law for the three gears, in place of three pid_node.

A centralised law (``lqr``) needs every gear's sample of t_k to command any valve; this
node gathers them (gear_hil.nodes.step_samples; each with its IMU sample of the same stamp
when the law needs the IMU, gear_hil.nodes.imu_pairing), steps the law once and publishes
the three valve commands stamped t_k. Each gear keeps its own safety layer
(gear_control.central: bad, stale and jumping samples, law errors, recovery, its
/diagnostics status ``<node>: <gear> safety``, e.g. ``central_controller: nose safety``).
Any law runs here: a law of one gear runs as its three-gear bank.
"""

from __future__ import annotations

import math
import time

from gear_control.central import CentralSafety
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.nodes.answers import answer, end_of_run, state_publisher, watch_imu
from gear_hil.nodes.imu_pairing import ImuFeed
from gear_hil.nodes.law_params import declare_central_law
from gear_hil.nodes.live_params import serve
from gear_hil.nodes.runner import fifo_or_warn, lean, run_node
from gear_hil.nodes.step_samples import StepSamples
from rclpy.clock import Clock, ClockType
from rclpy.node import Node


class CentralControllerNode(Node):
    """Subscribes the three /gear/<gear>/strut (and imu), publishes the three valve_cmd."""

    NODE_NAME = 'central_controller_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.law = declare_central_law(self)
        self.cfg = cfg = self.law.cfg
        self.safe = CentralSafety(self.law.law, cfg.safety, dt_s=cfg.dt_s,
                                  limit_m=self.law.limit_m, passive=cfg.passive)
        pub = itf.publisher_factory(self, cfg.realtime)
        self.pub_valve = [pub(itf.valve_topic(g)) for g in GEARS]
        self.pub_diag = pub(itf.DIAGNOSTICS)
        self.live = serve(self, self.law, self.safe.gears, self.pub_diag)  # ros2 param set
        self.status_names = [itf.status_name(self.get_name(), itf.CENTRAL_SAFETY_TASK.format(
            gear=g)) for g in GEARS]
        self.state = [state_publisher(self, g, s, cfg.publish_state)  # contract v1.2
                      for g, s in zip(GEARS, self.safe.gears)]
        self.strut = [itf.RAW[itf.strut_topic(g)] for g in GEARS]
        self.valve = [itf.RAW[itf.valve_topic(g)] for g in GEARS]
        self.steps = StepSamples(len(GEARS), 4)
        sub = itf.subscription_factory(self, cfg.realtime, raw=True)
        self.imu = None
        if self.safe.needs_imu:  # each gear's IMU sample of its strut sample's stamp
            self.imu = [ImuFeed(itf.imu_topic(g), itf.RAW[itf.imu_topic(g)].decode,
                                cfg.realtime, self.get_logger().warning, self.law.name)
                        for g in GEARS]
            for i, g in enumerate(GEARS):
                sub(itf.imu_topic(g), lambda d, i=i: self._ready(i, self.imu[i].add_imu(d)),
                    matched=self.imu[i].matched)
            watch_imu(self, self.imu, cfg.safety.imu_wait_s)  # a gear without: refuse to run
        for i, g in enumerate(GEARS):
            sub(itf.strut_topic(g), lambda data, i=i: self._on_strut(i, data),
                matched=None if self.imu is None else self.imu[i].strut_matched)
        self._unreadable = 0
        self._values = lambda: {  # for each status; unreadable: strut and IMU messages
            'unreadable_samples': self._unreadable + sum(f.unreadable for f in self.imu or ()),
            'incomplete_steps': self.steps.incomplete}
        if cfg.realtime:  # stale data is a real-time fault only, as in pid_node
            period = self.safe.gears[0].check_period_s
            self.create_timer(period, self._on_check,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
            itf.subscription_factory(self, True)(itf.DIAGNOSTICS,
                                                 lambda msg: end_of_run(self.safe, msg))
        if cfg.realtime and cfg.realtime_priority:
            fifo_or_warn(cfg.realtime_priority, self.get_logger())

    def _on_strut(self, i: int, data: bytes) -> None:
        try:
            t_ns, values = self.strut[i].decode(data)
        except itf.BadSample as bad:  # wrong names or lengths: a bad sample of that gear
            if bad.stamp_ns is None:
                self._unreadable += 1
                return
            t_ns, values = bad.stamp_ns, (math.nan,) * 3
        if self.imu is None:
            self._gather(i, t_ns, values, math.nan)
        else:
            self._ready(i, self.imu[i].add_strut(t_ns, values, time.monotonic_ns()))

    def _ready(self, i: int, ready) -> None:
        for t, v, a in ready:
            self._gather(i, t, v, a)

    def _gather(self, i: int, t_ns: int, values, accel: float) -> None:
        for t, step in self.steps.add(i, t_ns, (*values, accel)):
            self._act(self.safe.sample(t, step, time.monotonic_ns()))

    def _on_check(self) -> None:
        self._act(self.safe.check(time.monotonic_ns()))

    def _act(self, decisions) -> None:
        log = self.get_logger()
        for i, (d, safe) in enumerate(zip(decisions, self.safe.gears)):
            answer(d, safe, self.pub_valve[i], self.valve[i], self.pub_diag,
                   self.status_names[i], self._values, log, f'{GEARS[i]}: ',
                   hardware_id=GEARS[i], state=self.state[i])


def main(args=None):
    """Entry point of central_controller_node."""
    raise SystemExit(run_node(CentralControllerNode, args))


if __name__ == '__main__':
    main()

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

"""pid_node: one gear's controller over DDS (a thin shell over SafeController).

One process per gear, chosen by the parameter ``gear:=nose|left_main|right_main``; the
law by ``controller`` (default ``pid``, the paper's; docs/controllers.md). Each strut
sample (s, s_dot, Q at t_k) is answered by one valve command l_k stamped with its stamp.
A law that needs the airframe IMU also reads /gear/<gear>/imu and answers each strut
sample with the IMU sample of the same stamp (gear_hil.nodes.imu_pairing). Bad samples
(one without its IMU sample, for such a law), clock jumps and (real time only) stale strut
data make it command the safe position and report ERROR on /diagnostics
(gear_control.safety; docs/interfaces.md, "Controller safety").
"""

from __future__ import annotations

import math
import time

from gear_control.safety import Decision, SafeController
from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.nodes.answers import answer, end_of_run, state_publisher, watch_imu
from gear_hil.nodes.imu_pairing import ImuFeed
from gear_hil.nodes.law_params import declare_law
from gear_hil.nodes.live_params import serve
from gear_hil.nodes.runner import fifo_or_warn, lean, run_node
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node


class PidNode(Node):
    """Subscribes /gear/<gear>/strut, publishes /gear/<gear>/valve_cmd."""

    NODE_NAME = 'pid_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        gear = self.declare_parameter('gear', 'nose', ParameterDescriptor(
            description=f'which gear this controller drives (one of: {", ".join(GEARS)})',
            read_only=True)).value
        if gear not in GEARS:
            raise ParameterError('gear', f'must be one of {", ".join(GEARS)}, got {gear!r}')
        self.gear = gear
        self.status_name = itf.status_name(self.get_name(), itf.SAFETY_TASK)  # pid_nose: safety
        self.law = declare_law(self, gear)
        self.cfg = self.law.cfg
        self.safe = SafeController(self.law.law, self.cfg.safety, dt_s=self.cfg.dt_s,
                                   limit_m=self.law.limit_m, passive=self.cfg.passive)
        # The hot path is raw CDR (itf.RawTopic): bytes in, bytes out, no message objects.
        self.strut, self.valve = itf.RAW[itf.strut_topic(gear)], itf.RAW[itf.valve_topic(gear)]
        self.pub_valve = itf.publisher_factory(self, self.cfg.realtime)(itf.valve_topic(gear))
        self.pub_diag = itf.publisher_factory(self, self.cfg.realtime)(itf.DIAGNOSTICS)
        self.live = serve(self, self.law, [self.safe], self.pub_diag)  # ros2 param set
        self.state = state_publisher(self, gear, self.safe, self.cfg.publish_state)  # v1.2
        sub = itf.subscription_factory(self, self.cfg.realtime, raw=True)
        self.imu = None
        if self.safe.needs_imu:  # contract v1.1: the IMU sample of each strut sample's stamp
            topic = itf.imu_topic(gear)
            self.imu = ImuFeed(topic, itf.RAW[topic].decode, self.cfg.realtime,
                               self.get_logger().warning, self.law.name)
            sub(topic, lambda data: self._answer(self.imu.add_imu(data)),
                matched=self.imu.matched)
            watch_imu(self, [self.imu], self.cfg.safety.imu_wait_s)  # no IMU: refuse to run
        sub(itf.strut_topic(gear), self._on_strut,
            matched=None if self.imu is None else self.imu.strut_matched)
        self._unreadable = 0
        self._values = lambda: {'unreadable_samples': self._unreadable + (  # for each status
            0 if self.imu is None else self.imu.unreadable)}  # strut and IMU messages
        # Stale data is a real-time fault only: in lockstep the plant is the time master and
        # waits for every answer (its controller timeout covers a silent controller).
        self.stale_timer = None
        if self.cfg.realtime:
            self.stale_timer = self.create_timer(self.safe.check_period_s, self._on_check,
                                                 clock=Clock(clock_type=ClockType.STEADY_TIME))
            # The plant's last status ends the run: no stale fault while it shuts down.
            itf.subscription_factory(self, True)(itf.DIAGNOSTICS,
                                                 lambda msg: end_of_run(self.safe, msg))
        if self.cfg.realtime and self.cfg.realtime_priority:  # as a rig's controller would
            fifo_or_warn(self.cfg.realtime_priority, self.get_logger())

    @property
    def answered(self) -> int:
        """Count of the strut samples answered, by the PID or with the safe position."""
        return self.safe.counters['answered']

    @property
    def duplicates(self) -> int:
        """Strut samples ignored as duplicates."""
        return self.safe.counters['duplicates']

    def _on_strut(self, data: bytes) -> None:
        try:
            t_ns, (s, s_dot, force) = self.strut.decode(data)
        except itf.BadSample as bad:  # wrong joint names or lengths: a bad sample
            if bad.stamp_ns is None:  # not even a JointState: nothing to answer
                self._unreadable += 1
                if self._unreadable == 1:
                    self.get_logger().error(f'{bad}: dropped')
                return
            t_ns, s, s_dot, force = bad.stamp_ns, math.nan, math.nan, math.nan
        if self.imu is None:
            self._act(self.safe.sample(t_ns, s, s_dot, time.monotonic_ns(), force))
        else:
            self._answer(self.imu.add_strut(t_ns, (s, s_dot, force), time.monotonic_ns()))

    def _answer(self, ready) -> None:
        for t_ns, (s, s_dot, force), accel in ready:
            self._act(self.safe.sample(t_ns, s, s_dot, time.monotonic_ns(), force, accel))

    def _on_check(self) -> None:
        self._act(self.safe.check(time.monotonic_ns()))  # CLOCK_MONOTONIC: the steady clock

    def _act(self, d: Decision) -> None:
        answer(d, self.safe, self.pub_valve, self.valve, self.pub_diag, self.status_name,
               self._values, self.get_logger(), hardware_id=self.gear,
               state=self.state)


def main(args=None):
    """Entry point of pid_node."""
    raise SystemExit(run_node(PidNode, args))


if __name__ == '__main__':
    main()

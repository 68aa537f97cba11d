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

"""fault_node: relays faulted contract topics, applying a scenario's faults (docs/faults.md).

For each faulted topic it subscribes ``/fault_injection/in<topic>`` (the real publisher is
remapped there, ``gear_hil.stack.faults.remaps_for``) and republishes on the contract topic with
the contract QoS. Subscriptions are raw: a message no fault touches goes out as the same
bytes; only corrupt deserialises. Delays wait in a heap on the steady clock, so they never
hold up other messages. Fault windows starting and ending, and counters at 1 Hz, go to
/diagnostics as ``fault_node: fault injection``, hence into the recording.
"""

from __future__ import annotations

from array import array
import heapq

from gear_hil.bag.cdr import cdr_stamp_ns
from gear_hil.base.errors import ParameterError, ScenarioError
from gear_hil.contract import messages as itf
from gear_hil.contract.node_params import FaultNodeParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.runner import lean, run_node
from gear_hil.stack.faults import (apply_corrupt, IMU_FIELDS, in_topic, restamp, Scenario,
                                   TopicInjector)
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, JointState

_JOINT_FIELDS = ('position', 'velocity', 'effort')


class FaultNode(Node):
    """Subscribes /fault_injection/in<topic>, publishes <topic> with the faults applied."""

    NODE_NAME = 'fault_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = declare_params(self, FaultNodeParams)
        if not self.cfg.scenario_yaml:
            raise ParameterError('scenario_yaml', 'must name the scenario YAML')
        try:
            self.scenario = Scenario.from_yaml(self.cfg.scenario_yaml)
        except ScenarioError as exc:
            raise ParameterError('scenario_yaml', str(exc)) from None
        rt = self.cfg.realtime
        pub = itf.publisher_factory(self, rt)
        sub = itf.subscription_factory(self, rt, raw=True)
        self.injectors, self.pubs, self.subs = {}, {}, {}
        for topic in self.scenario.faulted_topics():
            self.injectors[topic] = TopicInjector(self.scenario.faults_of(topic),
                                                  self.scenario.seed)
            self.pubs[topic] = pub(topic)
            self.subs[topic] = sub(in_topic(topic),
                                   lambda data, t=topic: self._on_message(t, data), as_topic=topic)
        self.pub_diag = pub(itf.DIAGNOSTICS)
        self.status_name = itf.status_name(self.get_name(), itf.FAULT_TASK)
        self.stamp_ns = 0       # newest stamp seen: the diagnostics' simulation time
        self.relayed = 0        # messages published (copies included)
        self.queue: list[tuple[int, int, str, bytes]] = []  # (due ns, seq, topic, bytes)
        self.seq = 0
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.release_timer = self.create_timer(self.cfg.dt_s, self._release,
                                               clock=self.steady, autostart=False)
        self.create_timer(1.0, self._report, clock=self.steady)
        self.get_logger().info(f'faulting {", ".join(self.injectors) or "no topic"} '
                               f'({self.cfg.scenario_yaml})')

    def _on_message(self, topic: str, data: bytes) -> None:
        stamp = cdr_stamp_ns(data)
        self.stamp_ns = max(self.stamp_ns, stamp)
        d = self.injectors[topic].decide(stamp, data)
        for ev in d.events:
            self.pub_diag.publish(itf.diagnostics_msg(
                stamp, self.status_name, itf.WARN, ev.message,
                {'fault': ev.index, 'topic': topic, 'action': ev.fault.action,
                 'stamp_s': f'{stamp * 1e-9:.9f}'}))
        if d.drop:
            return
        out = data if d.hold is None else restamp(d.hold, stamp)
        if d.corrupt:
            out = self._corrupt(out, d.corrupt, topic in IMU_FIELDS)
        if d.delay_s > 0.0:
            due = self.steady.now().nanoseconds + int(round(d.delay_s * 1e9))
            for _ in range(d.copies):
                heapq.heappush(self.queue, (due, self.seq, topic, out))
                self.seq += 1
            if self.release_timer.is_canceled():
                self.release_timer.reset()
            return
        for _ in range(d.copies):
            self.pubs[topic].publish(out)
        self.relayed += d.copies

    @staticmethod
    def _corrupt(data: bytes, corrupt, imu: bool) -> bytes:
        if imu:  # sensor_msgs/Imu: every component of linear_acceleration
            msg = deserialize_message(data, Imu)
            v = msg.linear_acceleration
            written = apply_corrupt({'linear_acceleration': np.array([v.x, v.y, v.z])}, corrupt)
            v.x, v.y, v.z = (float(c) for c in written['linear_acceleration'])
            return serialize_message(msg)
        msg = deserialize_message(data, JointState)
        arrays = apply_corrupt({f: np.asarray(getattr(msg, f), float) for f in _JOINT_FIELDS},
                               corrupt)
        for f in _JOINT_FIELDS:
            setattr(msg, f, array('d', arrays[f]))
        return serialize_message(msg)

    def _release(self) -> None:
        """Publish every delayed message that is due, in due order; stop when none waits."""
        now = self.steady.now().nanoseconds
        while self.queue and self.queue[0][0] <= now:
            _, _, topic, data = heapq.heappop(self.queue)
            self.pubs[topic].publish(data)
            self.relayed += 1
        if not self.queue:
            self.release_timer.cancel()

    def _report(self) -> None:
        """Counters of every fault at 1 Hz: WARN while a window is open, else OK."""
        values: dict[str, object] = {'relayed': self.relayed, 'delayed_waiting': len(self.queue)}
        active = []
        for inj in self.injectors.values():
            values.update(inj.counts())
            active += [f.label() for i, f in inj.faults if inj.state[i] == 'active']
        self.pub_diag.publish(itf.diagnostics_msg(
            self.stamp_ns, self.status_name, itf.WARN if active else itf.OK,
            f'injecting {", ".join(active)}' if active else 'no fault active', values))


def main(args=None):
    """Entry point of fault_node."""
    raise SystemExit(run_node(FaultNode, args))


if __name__ == '__main__':
    main()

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

"""recorder_node: every contract topic to one recording, raw CDR, stamps as log time.

``output_path`` ending in ``.mcap`` is one file; any other path a rosbag2 bag folder
(metadata.yaml written when the file is finished; :mod:`gear_hil.bag.rosbag2`). With
``rosout`` it records /rosout too (logged at the newest /clock's time).

Subscriptions are raw (serialized): no message is deserialised. The log time of each message
is its simulation stamp, read from the CDR bytes (every contract type starts with a
builtin_interfaces/Time: Clock.clock or Header.stamp). The file is finished on SIGINT,
SIGTERM, or, in lockstep, once every step topic holds ``expected_steps`` messages.
"""

from __future__ import annotations

import json
from pathlib import Path

from gear_hil import __version__
from gear_hil.bag.cdr import cdr_stamp_ns
from gear_hil.bag.qos import qos_profiles_yaml
from gear_hil.bag.writer import new_recording
from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.contract.node_params import RecorderParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.peers import PeerGate
from gear_hil.nodes.runner import lean, run_node
from rcl_interfaces.msg import Log
from rclpy.node import Node
from rclpy.task import Future


class RecorderNode(Node):
    """Writes /clock, runway, struts, valve commands, airframe and /diagnostics."""

    NODE_NAME = 'recorder_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = declare_params(self, RecorderParams)
        if not self.cfg.output_path:
            raise ParameterError('output_path', 'must name the MCAP file to write')
        try:
            config = json.loads(self.cfg.run_config_json)
        except json.JSONDecodeError as exc:
            raise ParameterError('run_config_json', f'not JSON: {exc.msg}') from None
        Path(self.cfg.output_path).parent.mkdir(parents=True, exist_ok=True)
        meta = {'version': __version__, 'interface_version': str(itf.VERSION),
                'timing': 'realtime' if self.cfg.realtime else 'lockstep'}
        self.writer = new_recording(self.cfg.output_path, custom_data=meta, metadata={
            'gear_hil': {'config': json.dumps(config), **meta}})
        self.done = Future()
        self.last_stamp_ns = 0
        self.said_recording = False
        sub = itf.subscription_factory(self, self.cfg.realtime, raw=True)
        self.subs = {}
        self.peers = PeerGate()  # ready: a publisher on every step topic
        # The IMU topics only when told: a recording without them is the same as before v1.1.
        # The controller state topics (v1.2) likewise.
        self.step_topics = itf.step_topics(self.cfg.imu, self.cfg.controller_state)
        self.topics = itf.recorded_topics(self.cfg.imu, self.cfg.controller_state)
        self._short = set(self.step_topics)  # lockstep: step topics short of expected_steps
        for topic in self.topics:
            type_name = itf.TOPICS[topic]
            qos = qos_profiles_yaml([itf.topic_qos(topic, self.cfg.realtime)])
            self.writer.add_channel(topic, type_name, metadata={'offered_qos_profiles': qos})
            matched = self.peers.matched(topic) if topic in self.step_topics else None
            self.subs[topic] = sub(topic, lambda data, t=topic: self._on_message(t, data),
                                   matched=matched)
        if self.cfg.rosout:  # ROS 2's logs, at the simulation time they arrive
            self.topics += (itf.ROSOUT,)
            self.writer.add_channel(itf.ROSOUT, itf.ROSOUT_TYPE, metadata={
                'offered_qos_profiles': qos_profiles_yaml([itf.ROSOUT_QOS])})
            self.subs[itf.ROSOUT] = self.create_subscription(
                Log, itf.ROSOUT, self._on_log, itf.ROSOUT_QOS, raw=True)
        self.pub_diag = itf.publisher_factory(self, self.cfg.realtime)(itf.DIAGNOSTICS)
        self.create_timer(self.cfg.flush_period_s, self._tick)

    def _on_log(self, data: bytes) -> None:
        """Record a /rosout message: log time the newest /clock, publish time its own stamp."""
        if not self.writer.finished:
            self.writer.write(itf.ROSOUT, data, self.last_stamp_ns, cdr_stamp_ns(data))

    def _tick(self) -> None:
        """Close the open chunk; say what it holds and whether every step topic is matched.

        The ready status goes on while recording (whenever every step topic has a
        publisher), so a plant started again mid-run, after a fault, also waits until the
        recorder has matched its publishers before its first step.
        """
        if self.writer.finished:
            return
        self.writer.flush()
        ready = self.peers.ready()
        task, text = itf.RECORDER_READY
        name = itf.status_name(self.get_name(), itf.RECORDING_TASK)
        statuses = []
        counts = self.writer.counts
        if counts.get(itf.CLOCK):  # received against expected, per topic
            if not self.said_recording:  # once; gear-hil run waits for it after a restart
                self.said_recording = True
                self.get_logger().info(f'recording to {self.cfg.output_path} '
                                       f'(t = {self.last_stamp_ns * 1e-9:.3f} s)')
            n = self.cfg.expected_steps
            short = [t for t in self.step_topics if n and counts.get(t, 0) < n]
            statuses.append((itf.OK, 'recording', {
                'expected_steps': n, **{t: counts.get(t, 0) for t in self.topics},
                'topics_short_of_expected': len(short)}))
        peers = itf.status_name(self.get_name(), task)  # a status of its own, by name
        statuses = [(name, *s) for s in statuses]
        statuses.append((peers, itf.OK, text, None) if ready
                        else (peers, itf.WARN, 'waiting for publishers', None))
        msg = itf.diagnostics_msg(self.last_stamp_ns, *statuses[0])
        for status in statuses[1:]:
            msg.status.append(itf.diagnostics_msg(0, *status).status[0])
        self.pub_diag.publish(msg)

    def _on_message(self, topic: str, data: bytes) -> None:
        if self.writer.finished:
            return
        t_ns = cdr_stamp_ns(data)
        count = self.writer.write(topic, data, t_ns)
        if topic == itf.CLOCK:
            self.last_stamp_ns = t_ns
        if count == self.cfg.expected_steps and topic in self._short:  # counted up, once
            self._short.remove(topic)
            if not self._short and not self.done.done():
                self.done.set_result(True)

    def close(self) -> None:
        """Record the message counts and finish the file."""
        if self.writer.finished:
            return
        counts = self.writer.counts
        self.writer.add_metadata('gear_hil.counts', {
            'expected_steps': str(self.cfg.expected_steps),
            **{t: str(counts.get(t, 0)) for t in self.topics}})
        self.writer.finish()
        self.get_logger().info(f'wrote {sum(counts.values())} messages to '
                               f'{self.cfg.output_path}')


def main(args=None):
    """Entry point of recorder_node."""
    raise SystemExit(run_node(RecorderNode, args))


if __name__ == '__main__':
    main()

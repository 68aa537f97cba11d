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

"""Tests of gear_hil.nodes.recorder: every contract topic to one MCAP file, stamps as log time."""

import json

from gear_hil import __version__
from gear_hil.bag.cdr import cdr_stamp_ns
from gear_hil.bag.qos import qos_profiles_yaml
from gear_hil.bag.reader import read_run
from gear_hil.base.errors import GearHilError, ParameterError, RecordingExistsError
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.nodes.recorder import RecorderNode
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

DT = 0.7        # s: stamps cross whole seconds, so sec and nanosec both matter
N = 3
CONFIG = {'mode': 'active', 'runway': {'grade': 'D', 'seed': 4}}


def runway_values(k):
    """Return the runway elevation and rate of step k."""
    return [0.001 * k, -0.002 * k, 0.003], [0.1 * k, 0.2, -0.3 * k]


def message(topic, k):
    """Return the contract message of ``topic`` at step k (interface helpers)."""
    t = itf.step_time_ns(k, DT)
    if topic == itf.CLOCK:
        return itf.clock_msg(t)
    if topic == itf.RUNWAY:
        return itf.runway_msg(t, *runway_values(k))
    if topic == itf.AIRFRAME_STATE:
        return itf.airframe_state_msg(t, [0.01 * k] * 6, [0.02 * k] * 6)
    if topic == itf.AIRFRAME_ACCEL:
        return itf.accel_msg(t, 0.5 * k, 0.1, -0.1)
    if topic == itf.DIAGNOSTICS:
        return itf.diagnostics_msg(t, 'test', itf.OK, 'running', {'step': k})
    for g in GEARS:
        if topic == itf.strut_topic(g):
            return itf.strut_msg(g, t, 0.001 * k, 0.01, 100.0 * k)
        if topic == itf.valve_topic(g):
            return itf.valve_msg(g, t, -0.0001 * k)
        if topic == itf.imu_topic(g):
            return itf.imu_msg(g, t, 0.01 * k)
        if topic == itf.controller_state_topic(g):
            return itf.controller_state_msg(g, t, ('error_m', 'command_m'),
                                            (0.001 * k, -0.0001 * k))
    raise KeyError(topic)


class Publisher:
    """A test peer publishing on every contract topic a recording holds."""

    def __init__(self, ros, imu=False, state=False):
        self.node = ros.peer('recorder_peer')
        pub = itf.publisher_factory(self.node, False)
        self.pubs = {topic: pub(topic) for topic in itf.recorded_topics(imu, state)}
        assert ros.spin_until(lambda: all(p.get_subscription_count() >= 1
                                          for p in self.pubs.values()))

    def send(self, topic, k):
        """Publish the message of ``topic`` at step k."""
        self.pubs[topic].publish(message(topic, k))


class KeepingRecorder(RecorderNode):
    """A recorder_node that also keeps the /diagnostics messages it is handed."""

    def __init__(self, **kwargs):
        self.diagnostics = []
        super().__init__(**kwargs)

    def _on_message(self, topic, data):
        if topic == itf.DIAGNOSTICS:
            self.diagnostics.append(deserialize_message(data, itf.MESSAGE_TYPES[
                itf.TOPICS[topic]]))
        super()._on_message(topic, data)

    def has_status(self, name):
        """Return whether a /diagnostics status called ``name`` was handed over."""
        return any(st.name == name for m in self.diagnostics for st in m.status)


def test_records_every_topic_until_expected_steps_then_reads_back(ros, tmp_path):
    path = tmp_path / 'bags' / 'run.mcap'      # the directory is created
    node = ros.build(KeepingRecorder, output_path=str(path), expected_steps=N,
                     run_config_json=json.dumps(CONFIG))
    peer = Publisher(ros)
    peer.send(itf.DIAGNOSTICS, 0)
    for k in range(N):
        for topic in itf.STEP_TOPICS:
            if not (topic == itf.RUNWAY and k == N - 1):
                peer.send(topic, k)

    def step_counts(runway):
        want = {t: N for t in itf.STEP_TOPICS}
        want[itf.RUNWAY] = runway
        return lambda: {t: node.writer.counts[t] for t in itf.STEP_TOPICS} == want

    # One topic short of N: not done.
    assert ros.spin_until(step_counts(N - 1))
    assert not node.done.done()
    peer.send(itf.RUNWAY, N - 1)
    assert ros.spin_until(lambda: node.done.done())
    assert step_counts(N)()
    assert ros.spin_until(lambda: node.has_status('test'))

    node.close()
    node.close()                                # idempotent
    run = read_run(path)
    assert run.finished and run.profile == 'ros2'
    assert set(run.topics) == set(itf.recorded_topics())  # no IMU topic unless told
    assert {t: run.counts[t] for t in itf.STEP_TOPICS} == {t: N for t in itf.STEP_TOPICS}
    for topic in itf.recorded_topics():
        type_name = itf.TOPICS[topic]
        rec = run[topic]
        assert rec.type_name == type_name and rec.message_encoding == 'cdr'
        assert rec.channel_metadata['offered_qos_profiles'] == qos_profiles_yaml(
            [itf.topic_qos(topic, False)])
        assert list(rec.publish_time_ns) == list(rec.log_time_ns)
        assert [cdr_stamp_ns(d) for d in rec.data] == list(rec.log_time_ns)
        if topic != itf.DIAGNOSTICS:
            assert list(rec.log_time_ns) == [itf.step_time_ns(k, DT) for k in range(N)]
    # The recorded bytes are the published messages.
    for topic in itf.STEP_TOPICS:
        cls = itf.MESSAGE_TYPES[itf.TOPICS[topic]]
        assert [deserialize_message(d, cls) for d in run[topic].data] == [
            message(topic, k) for k in range(N)]
    for k, msg in enumerate(run.decode(itf.RUNWAY)):     # and other readers agree
        elevation, rate = runway_values(k)
        assert list(msg.name) == list(GEARS)
        np.testing.assert_array_equal(msg.position, elevation)
        np.testing.assert_array_equal(msg.velocity, rate)
    # Ours is among the /diagnostics (the recorder may add its own readiness reports).
    cls = itf.MESSAGE_TYPES[itf.TOPICS[itf.DIAGNOSTICS]]
    diags = [deserialize_message(d, cls) for d in run[itf.DIAGNOSTICS].data]
    assert [m for m in diags if m.status[0].name == 'test'] == [message(itf.DIAGNOSTICS, 0)]

    meta = run.metadata['gear_hil']
    assert json.loads(meta['config']) == CONFIG
    assert meta['version'] == __version__
    assert meta['interface_version'] == str(itf.VERSION)
    assert meta['timing'] == 'lockstep'
    assert dict(run.metadata['gear_hil.counts']) == {
        'expected_steps': str(N), **{t: str(n) for t, n in run.counts.items()}}


def test_it_says_ready_while_recording_so_a_restarted_plant_can_start(ros, tmp_path):
    node = ros.build(KeepingRecorder, output_path=str(tmp_path / 'run.mcap'),
                     flush_period_s=0.05)
    peer = Publisher(ros)
    for topic in itf.STEP_TOPICS:
        peer.send(topic, 1)

    def recording_and_ready():
        return any([(st.name, st.message) for st in m.status] == [
            ('recorder_node: recording', 'recording'), ('recorder_node: publishers', 'ready')]
            for m in node.diagnostics)
    assert ros.spin_until(recording_and_ready)
    # Once a step topic has no publisher (the plant died), it no longer says ready.
    peer.node.destroy_publisher(peer.pubs[itf.CLOCK])
    count = len(node.diagnostics)
    assert ros.spin_until(lambda: any(
        [st.message for st in m.status] == ['recording', 'waiting for publishers']
        for m in node.diagnostics[count:]))
    node.close()


def test_messages_after_close_are_ignored(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    node = ros.build(RecorderNode, output_path=str(path), expected_steps=1)
    peer = Publisher(ros)
    for topic in itf.STEP_TOPICS:
        peer.send(topic, 0)
    assert ros.spin_until(lambda: node.done.done())
    node.close()
    node._on_message(itf.CLOCK, serialize_message(itf.clock_msg(itf.step_time_ns(1, DT))))
    run = read_run(path)
    assert run.finished and run.counts[itf.CLOCK] == 1


def test_an_existing_file_is_never_overwritten(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    path.write_bytes(b'an earlier run')
    with pytest.raises(RecordingExistsError) as info:
        ros.build(RecorderNode, output_path=str(path))
    assert isinstance(info.value, GearHilError) and str(path) in str(info.value)
    assert path.read_bytes() == b'an earlier run'


def test_empty_output_path_is_a_parameter_error(ros):
    with pytest.raises(ParameterError) as info:
        ros.build(RecorderNode)
    assert info.value.field == 'output_path'


def test_bad_run_config_is_a_parameter_error(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    with pytest.raises(ParameterError) as info:
        ros.build(RecorderNode, output_path=str(path), run_config_json='{mode: active')
    assert info.value.field == 'run_config_json'
    assert not path.exists()


@pytest.mark.parametrize('name, value', [('expected_steps', -1), ('flush_period_s', 0.0),
                                         ('output_path', 3)])
def test_bad_parameter_is_a_parameter_error_naming_it(ros, tmp_path, name, value):
    params = {'output_path': str(tmp_path / 'run.mcap'), name: value}
    with pytest.raises(ParameterError) as info:
        ros.build(RecorderNode, **params)
    assert info.value.field == name


def test_told_of_the_imu_and_the_controller_state_the_recorder_waits_for_them(ros, tmp_path):
    path = tmp_path / 'imu.mcap'
    node = ros.build(KeepingRecorder, output_path=str(path), expected_steps=N, imu=True,
                     controller_state=True)
    # Matched on the IMU and controller state topics too: they are step topics then.
    peer = Publisher(ros, imu=True, state=True)
    for k in range(N):
        for topic in itf.STEP_TOPICS:
            peer.send(topic, k)
    assert ros.spin_until(lambda: all(node.writer.counts[t] == N for t in itf.STEP_TOPICS))
    assert not node.done.done()  # the IMU samples are not all in yet
    for k in range(N):
        for topic in itf.IMU_TOPICS:
            peer.send(topic, k)
    assert ros.spin_until(lambda: all(node.writer.counts[t] == N for t in itf.IMU_TOPICS))
    assert not node.done.done()  # nor the controller state
    for k in range(N):
        for topic in itf.CONTROLLER_STATE_TOPICS:
            peer.send(topic, k)
    assert ros.spin_until(lambda: node.done.done())
    node.close()
    run = read_run(path)
    assert list(run.topics) == list(itf.recorded_topics(imu=True, state=True))
    assert all(run.counts[t] == N for t in itf.IMU_TOPICS + itf.CONTROLLER_STATE_TOPICS)
    assert run['/gear/nose/imu'].type_name == 'sensor_msgs/msg/Imu'
    state = run['/gear/left_main/controller_state']
    assert state.type_name == 'sensor_msgs/msg/JointState'
    assert [list(m.position) for m in state.decode()] == [[0.001 * k, -0.0001 * k]
                                                          for k in range(N)]
    counts = run.metadata['gear_hil.counts']
    assert all(counts[t] == str(N) for t in itf.CONTROLLER_STATE_TOPICS)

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

"""Tests of gear_hil.nodes.fault: the relay applies a scenario's faults on the contract topic."""

import math
import time

from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.nodes.fault import FaultNode
from gear_hil.stack.faults import in_topic
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.ros  # starts node processes over DDS

DT = 0.001
STRUT = '/gear/nose/strut'
LEFT = '/gear/left_main/strut'

#: fault_node's /diagnostics status (diagnostic_updater's node: task).
STATUS = 'fault_node: fault injection'


def strut(k, gear='nose'):
    """Return the strut sample of step k (distinct values per step)."""
    return itf.strut_msg(gear, itf.step_time_ns(k, DT), 0.001 * k, 0.01 * k, 100.0 * k)


class Peer:
    """Publishes on the relay's input topics and collects the contract topics (raw)."""

    def __init__(self, ros, node, topics=(STRUT,)):
        self.ros, self.node = ros, ros.peer('fault_peer')
        self.pubs, self.got, self.when = {}, {t: [] for t in topics}, {t: [] for t in topics}
        self.diags = []
        self.wire = {t: [] for t in topics}  # the bytes on the input topic, as DDS sent them
        for topic in topics:
            self.pubs[topic] = self.node.create_publisher(
                JointState, in_topic(topic), itf.topic_qos(topic, False))
            self.node.create_subscription(
                JointState, in_topic(topic), self.wire[topic].append,
                itf.topic_qos(topic, False), raw=True)
            self.node.create_subscription(
                JointState, topic, lambda data, t=topic: self._got(t, data),
                itf.topic_qos(topic, False), raw=True)
        itf.subscription_factory(self.node, False)(
            itf.DIAGNOSTICS, lambda m: self.diags.extend(
                s for s in m.status if s.name == STATUS))
        assert ros.spin_until(lambda: all(
            p.get_subscription_count() >= 2 and node.pubs[t].get_subscription_count() >= 1
            for t, p in self.pubs.items()) and node.pub_diag.get_subscription_count() >= 1)

    def _got(self, topic, data):
        self.got[topic].append(data)
        self.when[topic].append(time.monotonic())

    def send(self, k, topic=STRUT, gear='nose'):
        """Publish step k on the input topic of ``topic``."""
        self.pubs[topic].publish(strut(k, gear))

    def messages(self, topic=STRUT):
        """Return the received messages of ``topic``, deserialised."""
        return [deserialize_message(d, JointState) for d in self.got[topic]]

    def stamps(self, topic=STRUT):
        """Return the received stamps of ``topic`` as step indices."""
        return [itf.step_of(itf.from_stamp(m.header.stamp), DT) for m in self.messages(topic)]


def build(ros, tmp_path, text, **params):
    """Write the scenario ``text`` and build a fault_node over it."""
    path = tmp_path / 'scenario.yaml'
    path.write_text(text, encoding='utf-8')
    return ros.build(FaultNode, scenario_yaml=str(path), dt_s=DT, **params)


def test_drop_drops_exactly_the_window_and_passes_the_rest_byte_identical(ros, tmp_path):
    node = build(ros, tmp_path, f"""faults:
  - {{topic: {STRUT}, action: drop, start_s: 0.003, end_s: 0.006}}
  - {{topic: {LEFT}, action: drop, start_s: 100.0}}
""")
    peer = Peer(ros, node, (STRUT, LEFT))
    for k in range(10):
        peer.send(k)
    for k in range(3):
        peer.send(k, LEFT, 'left_main')
    assert ros.spin_until(lambda: len(peer.got[STRUT]) >= 7 and len(peer.got[LEFT]) >= 3
                          and len(peer.wire[STRUT]) >= 10 and len(peer.wire[LEFT]) >= 3)
    ros.spin_until(lambda: False, 0.2)
    assert peer.stamps() == [0, 1, 2, 6, 7, 8, 9]
    wire = peer.wire[STRUT]
    assert peer.got[STRUT] == [wire[k] for k in (0, 1, 2, 6, 7, 8, 9)]  # bit for bit
    assert peer.got[LEFT] == peer.wire[LEFT]
    msgs = [s.message for s in peer.diags]
    assert f'drop {STRUT} started' in msgs and f'drop {STRUT} ended' in msgs
    assert all(s.level == bytes([itf.WARN]) for s in peer.diags if 'started' in s.message)
    assert node.injectors[STRUT].counters[0].hit == 3


def test_delay_delays_without_holding_up_other_messages(ros, tmp_path):
    node = build(ros, tmp_path, f"""faults:
  - {{topic: {STRUT}, action: delay, start_s: 0.0, end_s: 0.002, delay_s: 0.4}}
""")
    peer = Peer(ros, node)
    start = time.monotonic()
    for k in range(4):
        peer.send(k)
    assert ros.spin_until(lambda: len(peer.got[STRUT]) >= 4)
    assert peer.stamps() == [2, 3, 0, 1]  # the undelayed ones overtake: nothing held up
    assert all(t - start >= 0.4 for t in peer.when[STRUT][2:])
    assert node.release_timer.is_canceled()  # nothing left waiting


def test_duplicate_doubles_the_window(ros, tmp_path):
    node = build(ros, tmp_path, f"""faults:
  - {{topic: {STRUT}, action: duplicate, start_s: 0.001, end_s: 0.003}}
""")
    peer = Peer(ros, node)
    for k in range(4):
        peer.send(k)
    assert ros.spin_until(lambda: len(peer.got[STRUT]) >= 6 and len(peer.wire[STRUT]) >= 4)
    assert peer.stamps() == [0, 1, 1, 2, 2, 3]
    assert peer.got[STRUT][1] == peer.got[STRUT][2] == peer.wire[STRUT][1]


@pytest.mark.parametrize('value, check', [('nan', math.isnan), ('-inf', lambda v: v == -math.inf),
                                          ('5.0e3', lambda v: v == 5000.0)])
def test_corrupt_writes_the_value_into_the_field(ros, tmp_path, value, check):
    node = build(ros, tmp_path, f"""faults:
  - {{topic: {STRUT}, action: corrupt, start_s: 0.001, end_s: 0.002, field: effort,
     value: {value}}}
""")
    peer = Peer(ros, node)
    for k in range(3):
        peer.send(k)
    assert ros.spin_until(lambda: len(peer.got[STRUT]) >= 3)
    m = peer.messages()
    assert [x.effort[0] for x in (m[0], m[2])] == [0.0, 200.0]
    assert check(m[1].effort[0])
    assert m[1].position[0] == 0.001 and m[1].velocity[0] == 0.01
    assert itf.from_stamp(m[1].header.stamp) == itf.step_time_ns(1, DT)
    assert list(m[1].name) == ['nose']


def test_corrupt_writes_the_value_into_the_imus_acceleration(ros, tmp_path):
    # The airframe IMU (contract v1.1): every component of linear_acceleration, the rest of
    # the message as it came.
    from sensor_msgs.msg import Imu

    topic = '/gear/nose/imu'
    node = build(ros, tmp_path, f"""faults:
  - {{topic: {topic}, action: corrupt, start_s: 0.001, end_s: 0.002,
     field: linear_acceleration, value: nan}}
""")
    peer = ros.peer('imu_peer')
    pub = peer.create_publisher(Imu, in_topic(topic), itf.topic_qos(topic, False))
    got = []
    peer.create_subscription(Imu, topic, got.append, itf.topic_qos(topic, False))
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 1
                          and node.pubs[topic].get_subscription_count() >= 1)
    for k in range(3):
        pub.publish(itf.imu_msg('nose', itf.step_time_ns(k, DT), 0.1 * k))
    assert ros.spin_until(lambda: len(got) >= 3)
    z = [m.linear_acceleration.z for m in got]
    assert math.isnan(z[1]) and math.isnan(got[1].linear_acceleration.x)
    assert z[0] == pytest.approx(itf.imu_specific_force(0.0))
    assert z[2] == pytest.approx(itf.imu_specific_force(0.2))
    assert got[1].header.frame_id == 'nose_attachment'
    assert got[1].orientation_covariance[0] == -1.0


def test_freeze_holds_the_values_with_fresh_stamps(ros, tmp_path):
    node = build(ros, tmp_path, f"""faults:
  - {{topic: {STRUT}, action: freeze, start_s: 0.002, end_s: 0.005}}
""")
    peer = Peer(ros, node)
    for k in range(7):
        peer.send(k)
    assert ros.spin_until(lambda: len(peer.got[STRUT]) >= 7 and len(peer.wire[STRUT]) >= 7)
    sent = peer.wire[STRUT]
    assert peer.stamps() == list(range(7))
    values = [itf.strut_values('nose', m) for m in peer.messages()]
    held = itf.strut_values('nose', strut(1))
    assert values[2:5] == [held] * 3
    assert values[5] == itf.strut_values('nose', strut(5))
    assert peer.got[STRUT][5:] == sent[5:] and peer.got[STRUT][:2] == sent[:2]


def test_counters_are_reported_at_1_hz(ros, tmp_path):
    node = build(ros, tmp_path, f"""faults:
  - {{topic: {STRUT}, action: drop, start_s: 0.0, probability: 0.5}}
""")
    peer = Peer(ros, node)
    for k in range(20):
        peer.send(k)
    seen = f'0.drop {STRUT}.seen'

    def reports():
        return [{kv.key: kv.value for kv in s.values} | {'level': s.level, 'text': s.message}
                for s in peer.diags if s.message.startswith('injecting')]

    assert ros.spin_until(lambda: any(r[seen] == '20' for r in reports()), 4.0)
    report = next(r for r in reports() if r[seen] == '20')
    assert report['level'] == bytes([itf.WARN]) and report['text'] == f'injecting drop {STRUT}'
    hit = int(report[f'0.drop {STRUT}.hit'])
    assert 0 < hit < 20 and int(report['relayed']) == 20 - hit
    assert ros.spin_until(lambda: len(peer.got[STRUT]) >= 20 - hit)
    ros.spin_until(lambda: False, 0.1)
    assert len(peer.got[STRUT]) == 20 - hit


def test_a_bad_scenario_is_a_parameter_error_naming_it(ros, tmp_path):
    with pytest.raises(ParameterError, match=r'scenario_yaml: .*faults\[0\]\.end_s'):
        build(ros, tmp_path, f'faults: [{{topic: {STRUT}, action: drop, start_s: 1, '
                             'end_s: 0.5}]')
    with pytest.raises(ParameterError, match='must name the scenario'):
        ros.build(FaultNode)


def test_standalone_process_with_a_remapped_publisher(ros, tmp_path):
    """`fault_node --ros-args -p scenario_yaml:=...` plus remaps_for's remap on the publisher."""
    import os
    import signal
    import subprocess
    import sys

    from gear_hil.stack.faults import remaps_for, Scenario
    from rclpy.node import Node

    path = tmp_path / 'scenario.yaml'
    path.write_text(f'faults: [{{topic: {STRUT}, action: drop, start_s: 0.002, '
                    'end_s: 0.004}]\n', encoding='utf-8')
    proc = subprocess.Popen([sys.executable, '-m', 'gear_hil.nodes.fault', '--ros-args', '-p',
                             f'scenario_yaml:={path}'], stderr=subprocess.PIPE, text=True)
    try:
        remap = remaps_for(Scenario.from_yaml(path))['plant_node']
        plant = ros.add(Node('plant_node', context=ros.ctx, cli_args=['--ros-args', *remap]))
        pub = itf.publisher_factory(plant, False)(STRUT)
        assert pub.topic_name == in_topic(STRUT)
        consumer = ros.peer('consumer')
        got = []
        itf.subscription_factory(consumer, False)(
            STRUT, lambda m: got.append(itf.step_of(itf.from_stamp(m.header.stamp), DT)))
        assert ros.spin_until(lambda: pub.get_subscription_count() >= 1
                              and consumer.count_publishers(STRUT) >= 1, 20.0)
        ros.spin_until(lambda: False, 0.5)  # the relay's writer matches the consumer
        for k in range(6):
            pub.publish(strut(k))
        assert ros.spin_until(lambda: len(got) >= 4)
        ros.spin_until(lambda: False, 0.2)
        assert got == [0, 1, 4, 5]
    finally:
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err


def test_standalone_bad_scenario_exits_2_with_one_line(tmp_path):
    import subprocess
    import sys

    path = tmp_path / 'bad.yaml'
    path.write_text('faults: [{topic: /gear/nose/strut, action: melt, start_s: 0}]\n',
                    encoding='utf-8')
    run = subprocess.run([sys.executable, '-m', 'gear_hil.nodes.fault', '--ros-args', '-p',
                          f'scenario_yaml:={path}'], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f'[fault_node] invalid parameter scenario_yaml: {path}: faults[0].action: unknown '
        "topic action 'melt' (expected one of drop, delay, duplicate, corrupt, freeze)"]


def test_the_faulted_stream_and_each_fault_are_in_the_recording(ros, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from gear_hil.bag.reader import read_run
    from gear_hil.nodes.recorder import RecorderNode

    node = build(ros, tmp_path, f"""faults:
  - {{topic: {STRUT}, action: drop, start_s: 0.001, end_s: 0.002}}
""")
    path = tmp_path / 'run.mcap'
    recorder = ros.build(RecorderNode, output_path=str(path))
    peer = Peer(ros, node)
    assert ros.spin_until(lambda: recorder.subs[STRUT].get_publisher_count() >= 1
                          and node.pubs[STRUT].get_subscription_count() >= 2
                          and node.pub_diag.get_subscription_count() >= 2)
    for k in range(4):
        peer.send(k)
    assert ros.spin_until(lambda: recorder.writer.counts.get(STRUT, 0) >= 3 and sum(
        'ended' in s.message for s in peer.diags) >= 1)
    ros.spin_until(lambda: False, 0.3)
    recorder.close()
    run = read_run(path)
    assert list(run[STRUT].log_time_ns) == [itf.step_time_ns(k, DT) for k in (0, 2, 3)]
    statuses = [s for d in run[itf.DIAGNOSTICS].data
                for s in deserialize_message(d, DiagnosticArray).status if s.name == STATUS]
    edges = [s for s in statuses if s.message.endswith(('started', 'ended'))]
    assert [s.message for s in edges] == [f'drop {STRUT} started', f'drop {STRUT} ended']
    assert all(s.level == bytes([itf.WARN]) for s in edges)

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

"""Tests of gear_hil.nodes.live_params: a controller's gains set while it runs."""

import math
import os
from pathlib import Path
import signal
import subprocess
import sys

from gear_control.node import PidNode
from gear_control.params import ControllerParams
from gear_control.pid import DiscretePid
from gear_hil.bag.reader import read_run
from gear_hil.cli.main import main as gear_hil
from gear_hil.contract import messages as itf
from gear_hil.contract.topics import SAFE_VALVE_M
from gear_hil.nodes.central import CentralControllerNode
import numpy as np
import pytest

DT = 0.001
LEFT = ControllerParams().left_main


class Peer:
    """Publishes one gear's strut samples; collects its commands and /diagnostics statuses."""

    def __init__(self, ros, node, gear):
        self.node = ros.peer(f'live_peer_{gear}')
        self.gear = gear
        self.pub = itf.publisher_factory(self.node, False)(itf.strut_topic(gear))
        self.answers, self.statuses = [], []
        sub = itf.subscription_factory(self.node, False)
        sub(itf.valve_topic(gear), lambda m: self.answers.append(itf.valve_value(gear, m)))
        sub(itf.DIAGNOSTICS, lambda m: self.statuses.extend(
            (itf.from_stamp(m.header.stamp), s.name, s.message,
             {kv.key: kv.value for kv in s.values}) for s in m.status))
        assert ros.spin_until(lambda: self.pub.get_subscription_count() >= 1
                              and node.pub_diag.get_subscription_count() >= 1)

    def send(self, ros, ks, s):
        for k in ks:
            self.pub.publish(itf.strut_msg(self.gear, itf.step_time_ns(k, DT), s[k], 0.0, 0.0))
        n = ks[-1] + 1
        assert ros.spin_until(lambda: len(self.answers) >= n)


def test_a_set_between_samples_applies_from_the_next_one_bumplessly_and_is_reported(ros):
    from rclpy.parameter import Parameter

    node = ros.build(PidNode, gear='left_main', dt_s=DT)
    peer = Peer(ros, node, 'left_main')
    s = [0.003 * math.sin(0.2 * k) for k in range(80)]
    peer.send(ros, range(40), s)
    result = node.set_parameters_atomically([Parameter('pid.gains.kp', value=0.2),
                                             Parameter('pid.gains.ki_per_s', value=40.0)])
    assert result.successful, result.reason
    peer.send(ros, range(40, 80), s)
    # The offline PID retuned after the same sample: the same commands, bit for bit.
    new = LEFT.replace(gains=LEFT.gains.replace(kp=0.2, ki_per_s=40.0))
    ref = DiscretePid(LEFT, DT)
    want = [ref.update(x) for x in s[:40]]
    ref.retune(new)()
    want += [ref.update(x) for x in s[40:]]
    assert peer.answers == want
    untuned = DiscretePid(LEFT, DT)
    assert [untuned.update(x) for x in s][40:] != want[40:]
    assert ros.spin_until(lambda: any(st[1] == 'pid_node: parameters' for st in peer.statuses))
    stamp, _, message, values = next(st for st in peer.statuses
                                     if st[1] == 'pid_node: parameters')
    assert stamp == itf.step_time_ns(39, DT)  # the last sample of the old gains
    assert message == 'set pid.gains.kp: 0.6 -> 0.2, pid.gains.ki_per_s: 190.0 -> 40.0'
    assert values == {'pid.gains.kp': '0.2', 'pid.gains.ki_per_s': '40.0', 'changes': '1'}


def test_a_refused_set_changes_nothing_and_says_why_in_one_line(ros):
    from rclpy.parameter import Parameter

    node = ros.build(PidNode, gear='left_main', dt_s=DT)
    for params in ([Parameter('pid.gains.kp', value=0.2),
                    Parameter('pid.output_limit_m', value=0.0)],  # the dataclass refuses
                   [Parameter('pid.gains.kp', value=0.2),
                    Parameter('pid.reference_m', value=0.01)],    # read-only
                   [Parameter('use_sim_time', value=True)]):
        result = node.set_parameters_atomically(params)
        assert not result.successful and '\n' not in result.reason
    assert 'must be > 0, got 0.0' in node.set_parameters_atomically(
        [Parameter('pid.output_limit_m', value=0.0)]).reason
    assert node.law.law.pid.params == (LEFT,) and node.live.changes == 0
    assert node.get_parameter('pid.gains.kp').value == LEFT.gains.kp
    assert node.safe.limit_m == LEFT.output_limit_m
    assert node.set_parameters([Parameter('pid.output_limit_m', value=0.002)])[0].successful
    assert node.safe.limit_m == 0.002  # the PID's limit is its command limit


def test_the_central_node_tunes_each_gears_section_and_the_lqr_its_margin(ros):
    from rclpy.parameter import Parameter

    sky = ros.build(CentralControllerNode, controller='skyhook', dt_s=DT)
    assert sky.set_parameters([Parameter('law.right_main.skyhook_damping_n_s_per_m',
                                         value=1000.0)])[0].successful
    assert sky.law.law.params[2].skyhook_damping_n_s_per_m == 1000.0
    lqr = ros.build(CentralControllerNode, controller='lqr', dt_s=0.002)
    assert lqr.live.live.names == ('law.gain_margin',)
    assert lqr.set_parameters([Parameter('law.gain_margin', value=2.0)])[0].successful
    assert lqr.law.law.params.gain_margin == 2.0
    refused = lqr.set_parameters([Parameter('law.travel_scale_m', value=0.2)])[0]
    assert not refused.successful and 'read-only' in refused.reason
    assert lqr.describe_parameter('law.travel_scale_m').read_only


class Collect:
    """Stands in for a node's /diagnostics publisher: keeps each status."""

    def __init__(self):
        self.statuses = []

    def publish(self, msg):
        """Keep the message's statuses."""
        self.statuses.extend(msg.status)


class Buggy:
    """A user law's bugs around the running PID: its retune, or its commit, raises."""

    def __init__(self, law, where):
        self.law, self.where = law, where

    def retune(self, params):
        """Raise a KeyError (check) or return a commit that half commits, then raises."""
        if self.where == 'check':
            raise KeyError('gains')
        commit = self.law.retune(params)

        def half() -> None:
            commit()
            raise RuntimeError('lost the filter state')
        return half


def test_a_laws_bug_in_a_set_is_a_refusal_or_an_error_status_and_the_node_runs_on(ros):
    from rclpy.parameter import Parameter

    node = ros.build(PidNode, gear='left_main', dt_s=DT)
    served = node.live
    served.pub_diag = diag = Collect()
    pid = served.live.law
    served.live.law = Buggy(pid, 'check')
    refused = node.set_parameters([Parameter('pid.gains.kp', value=0.2)])[0]
    assert not refused.successful
    assert refused.reason == "pid.gains.kp: retune raised KeyError: 'gains'"
    assert node.get_parameter('pid.gains.kp').value == LEFT.gains.kp and diag.statuses == []
    served.live.law = Buggy(pid, 'commit')
    assert node.set_parameters([Parameter('pid.gains.kp', value=0.2)])[0].successful
    (status,) = diag.statuses
    assert status.level == bytes([itf.ERROR]) and status.hardware_id == 'left_main'
    assert status.message == (
        'commit of pid.gains.kp: 0.6 -> 0.2 raised RuntimeError: lost the filter state; the '
        'law runs on as that commit left it (perhaps part of the change)')
    assert served.live.params == LEFT  # its commit did not return: the old ones
    served.live.law = pid
    assert node.set_parameters([Parameter('pid.gains.kp', value=0.3)])[0].successful
    last = diag.statuses[-1]
    assert last.level == bytes([itf.OK]) and last.hardware_id == 'left_main'
    assert last.message == 'set pid.gains.kp: 0.6 -> 0.3'
    assert pid.pid.params[0].gains.kp == 0.3
    assert ros.build(CentralControllerNode, controller='skyhook', dt_s=DT).live.hardware_id \
        == 'none'


# ------------------------------------------------------------ a real-time run over DDS

RATE_HZ = 100


@pytest.mark.slow
@pytest.mark.realtime  # timing matters: make test runs it alone
def test_a_set_during_a_real_time_run_changes_the_commands_from_the_next_samples_on(
        ros, tmp_path, capsys):
    """gear-hil run --realtime; gear-hil param set during it; the recording shows the change.

    The left main gear's PID is proportional only (ki = kd = 0) so that each command is a
    function of its own sample: l_k = clip(kp (0 - s_k), +/-L), whatever the run's timing.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    params = tmp_path / 'p.yaml'
    params.write_text('controller:\n  left_main:\n    gains: {kp: 0.2, ki_per_s: 0.0, '
                      'kd_s: 0.0}\n', encoding='utf-8')
    out = tmp_path / 'live.mcap'
    held = []  # the recorder's count of left-main commands, from its statuses
    ros.peer('live_watcher').create_subscription(
        DiagnosticArray, itf.DIAGNOSTICS, lambda m: held.extend(
            int(kv.value) for s in m.status if s.name == 'recorder_node: recording'
            for kv in s.values if kv.key == itf.valve_topic('left_main')),
        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    domain = os.environ['ROS_DOMAIN_ID']
    p = subprocess.Popen([sys.executable, '-m', 'gear_hil.cli.main', 'run', '--realtime',
                          '--rate', str(RATE_HZ), '--duration', '300', '--settle', '0.2',
                          '--quiet', '--params', str(params), '--out', str(out),
                          '--domain-id', domain], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, cwd=Path(__file__).parents[3])
    try:
        assert ros.spin_until(lambda: p.poll() is None and held and held[-1] >= RATE_HZ // 2,
                              timeout_s=180), p.poll()
        assert gear_hil(['param', 'set', 'pid_left_main', 'pid.gains.kp', '0.05',
                         '--domain-id', domain, '--timeout', '20']) == 0
        assert gear_hil(['param', 'set', 'pid_left_main', 'pid.output_limit_m', '0',
                         '--domain-id', domain, '--timeout', '20']) == 2
        assert gear_hil(['param', 'get', 'pid_left_main', 'pid.gains.kp',
                         '--domain-id', domain, '--timeout', '20']) == 0
        said = capsys.readouterr()
        assert said.out == 'Set parameter successful\nDouble value is: 0.05\n', said
        assert said.err == ('gear-hil: error: node /pid_left_main refused pid.output_limit_m'
                            ' = 0: must be > 0, got 0.0\n'), said
        mark = held[-1]
        assert ros.spin_until(lambda: p.poll() is None and held[-1] >= mark + RATE_HZ // 2,
                              timeout_s=120)
    finally:
        p.send_signal(signal.SIGINT)  # as Ctrl-C: every process stopped, the file finished
        _, err = p.communicate(timeout=300)
    assert 'interrupted; every process stopped' in err, err
    run = read_run(out)
    changes = [(m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec, st)
               for m in run.decode(itf.DIAGNOSTICS) for st in m.status
               if st.name == 'pid_left_main: parameters']
    assert len(changes) == 1, changes  # the refused set left no record
    set_ns, status = changes[0]
    assert {kv.key: kv.value for kv in status.values}['pid.gains.kp'] == '0.05'
    strut, valve = (itf.RAW[itf.strut_topic('left_main')], itf.RAW[itf.valve_topic('left_main')])
    s = dict(strut.decode(d) for d in run[itf.strut_topic('left_main')].data)
    limit = LEFT.output_limit_m
    before = after = 0
    for t, (cmd,) in (valve.decode(d) for d in run[itf.valve_topic('left_main')].data):
        if t not in s:  # no sample of that stamp: the stale check's safe position
            assert cmd == SAFE_VALVE_M, (t, cmd)
            continue
        kp = 0.2 if t <= set_ns else 0.05
        want = float(np.clip(kp * (0.0 - s[t][0]), -limit, limit))
        if cmd == SAFE_VALVE_M and want != SAFE_VALVE_M:  # a stale-data fault (real time)
            continue
        assert cmd == want, (t, set_ns, cmd, want)
        before, after = before + (t <= set_ns), after + (t > set_ns)
    assert before >= RATE_HZ // 4 and after >= RATE_HZ // 4, (before, after)

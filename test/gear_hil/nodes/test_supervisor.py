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

"""Tests of gear_hil.nodes.supervisor: simulation time out, ``gear-hil run`` statuses in."""

import io
import json
import os
import threading

from gear_hil.contract import messages as itf
from gear_hil.nodes.supervisor import parse_options, parse_request, SupervisorNode
import pytest

pytestmark = pytest.mark.ros  # starts node processes over DDS

NAME = 'gear_hil_supervisor: processes'  # its status: diagnostic_updater's node: task


def test_parse_request_takes_level_message_and_values():
    line = json.dumps({'level': itf.WARN, 'message': 'killed pid_nose', 'values': {'t_s': 1}})
    assert parse_request(line) == (itf.WARN, 'killed pid_nose', {'t_s': 1})
    assert parse_request('{"message": "ok"}') == (itf.OK, 'ok', {})
    for bad in ('{"level": 7, "message": "x"}', '{"level": 0}', '[1, 2]',
                '{"message": "x", "values": [1]}', 'not json'):
        with pytest.raises(ValueError):
            parse_request(bad)


def test_options_before_ros_args():
    opt = parse_options(['--realtime', '--clock-topic', '/fault_injection/in/clock'])
    assert opt.realtime and opt.clock_topic == '/fault_injection/in/clock'
    assert parse_options([]).clock_topic == '/clock' and not parse_options([]).realtime


class Pipe(io.TextIOBase):
    """A blocking line source the test writes to (the supervisor's stdin)."""

    def __init__(self):
        self.lines, self.cond, self.closed_ = [], threading.Condition(), False

    def put(self, line):
        with self.cond:
            self.lines.append(line)
            self.cond.notify()

    def close_input(self):
        with self.cond:
            self.closed_ = True
            self.cond.notify()

    def __iter__(self):
        while True:
            with self.cond:
                self.cond.wait_for(lambda: self.lines or self.closed_)
                if not self.lines:
                    return
                line = self.lines.pop(0)
            yield line


def test_reports_clock_and_publishes_requests_stamped_with_it(ros):
    pipe, out = Pipe(), io.StringIO()

    class Node(SupervisorNode):
        def __init__(self, **kwargs):
            super().__init__(parse_options(['--period', '0.01']), pipe, out, **kwargs)

    node = ros.build(Node)
    peer = ros.peer('supervisor_peer')
    clock = itf.publisher_factory(peer, False)(itf.CLOCK)
    got = []
    itf.subscription_factory(peer, False)(itf.DIAGNOSTICS, got.append)
    assert ros.spin_until(lambda: clock.get_subscription_count() >= 1
                          and node.pub_diag.get_subscription_count() >= 1)
    assert ros.spin_until(lambda: 'matched 1' in out.getvalue())
    clock.publish(itf.clock_msg(1_250_000_000))
    assert ros.spin_until(lambda: 'clock 1250000000' in out.getvalue())
    pipe.put(json.dumps({'level': itf.WARN, 'message': 'killed pid_nose (SIGKILL)',
                         'values': {'node': 'pid_nose'}}) + '\n')
    pipe.put('garbage\n')  # ignored, with a line on stderr
    assert ros.spin_until(lambda: any(s.name == NAME for m in got for s in m.status))
    msg = next(m for m in got if m.status[0].name == NAME)
    status = msg.status[0]
    assert status.level == bytes([itf.WARN]) and status.message == 'killed pid_nose (SIGKILL)'
    assert [(kv.key, kv.value) for kv in status.values] == [('node', 'pid_nose')]
    assert itf.from_stamp(msg.header.stamp) == 1_250_000_000
    # An older /clock (one still in flight) never moves the time back.
    clock.publish(itf.clock_msg(1_000_000_000))
    ros.spin_until(lambda: False, timeout_s=0.2)
    assert node.t_ns == 1_250_000_000
    pipe.close_input()  # end of input (gear-hil run gone): the node is done
    assert ros.spin_until(lambda: node.done.done())


def test_main_ends_when_its_input_closes():
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, '-m', 'gear_hil.nodes.supervisor', '--ros-args',
                           '-r', '__node:=supervisor_test'], input='', capture_output=True,
                          text=True, timeout=60, env=os.environ.copy())
    assert proc.returncode == 0, proc.stderr  # it did not wait for a Ctrl-C
    assert 'clock' not in proc.stdout  # no /clock seen, no time reported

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

"""Tests of gear_hil.nodes.answers: a controller node's commands, statuses and log lines."""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from gear_control.safety import Decision, FAULT_REPORT, OK, PERIODIC_REPORT, RESUMED_REPORT
from gear_hil.contract import messages as itf
from gear_hil.nodes.answers import answer, end_of_run


class _Pub:
    def __init__(self):
        self.sent = []

    def publish(self, msg):
        self.sent.append(msg)


class _Log:
    def __init__(self):
        self.lines = []

    def error(self, text):
        self.lines.append(('error', text))

    def info(self, text):
        self.lines.append(('info', text))


class _Safe:
    faulted, message = True, 'bad_sample: s = nan m'

    def __init__(self):
        self.ends = []

    def status_values(self):
        return {'answered': 3}

    def end_of_data(self, n):
        self.ends.append(n)


def _run(report, command=0.0005):
    pubs, log, asked = (_Pub(), _Pub()), _Log(), []
    valve = itf.RAW[itf.valve_topic('nose')]

    def values():
        asked.append(1)
        return {'unreadable_samples': 2}
    answer(Decision(OK, command, 7_000_000, report), _Safe(), pubs[0], valve, pubs[1],
           'pid_nose: safety', values, log, 'nose: ', hardware_id='nose')
    return pubs, log, asked, valve


def test_a_command_goes_out_as_raw_cdr_and_a_status_only_with_a_report():
    (valve_pub, diag), log, asked, valve = _run(None)
    assert [valve.decode(b) for b in valve_pub.sent] == [(7_000_000, (0.0005,))]
    assert diag.sent == [] and log.lines == [] and asked == []  # values() not even called
    (valve_pub, diag), log, asked, _ = _run(PERIODIC_REPORT, command=None)
    assert valve_pub.sent == [] and len(diag.sent) == 1 and log.lines == [] and asked == [1]
    st = diag.sent[0].status[0]
    want = ('pid_nose: safety', 'nose', bytes([itf.ERROR]), 'bad_sample: s = nan m')
    assert (st.name, st.hardware_id, st.level, st.message) == want
    values = {kv.key: kv.value for kv in st.values}
    assert values == {'answered': '3', 'unreadable_samples': '2'}


def test_a_fault_and_a_resume_are_logged_with_the_gear():
    assert _run(FAULT_REPORT)[1].lines == [
        ('error', 'nose: bad_sample: s = nan m; commanding the safe position')]
    assert _run(RESUMED_REPORT)[1].lines == [
        ('info', 'nose: good strut data again; control resumed')]


def test_the_plants_last_status_ends_the_data():
    safe = _Safe()
    last = DiagnosticStatus(name='plant_node: step loop', values=[
        KeyValue(key='step', value='500'), KeyValue(key='steps_total', value='500')])
    other = DiagnosticStatus(name='recorder_node: recording')
    end_of_run(safe, DiagnosticArray(status=[other, last]))
    assert safe.ends == [500]
    end_of_run(safe, DiagnosticArray(status=[other]))
    assert safe.ends == [500]


def test_the_controller_state_goes_out_with_each_command_and_only_then():
    from gear_control.pid import PidLaw
    from gear_control.params import ControllerParams
    from gear_control.safety import SafeController, SafetyParams
    from gear_hil.nodes.answers import state_publisher

    class _Node:
        class cfg:  # noqa: N801 (a node's parameters, as the nodes keep them)
            realtime = False

        def __init__(self):
            self.pubs = {}

        def create_publisher(self, msg_type, topic, qos, **kwargs):
            self.pubs[topic] = (_Pub(), qos)
            return self.pubs[topic][0]

    safe = SafeController(PidLaw(ControllerParams().nose, 0.001), SafetyParams(), dt_s=0.001,
                          limit_m=0.001)
    node = _Node()
    assert state_publisher(node, 'nose', safe, False) is None and node.pubs == {}
    state = state_publisher(node, 'nose', safe, True)
    pub, qos = node.pubs['/gear/nose/controller_state']
    assert qos is itf.LOCKSTEP_QOS
    d = safe.sample(7_000_000, 1e-3, 0.0, 0)
    answer(d, safe, _Pub(), itf.RAW[itf.valve_topic('nose')], _Pub(), 'pid_node/nose',
           dict, _Log(), state=state)
    answer(Decision(OK, None, 8_000_000), safe, _Pub(), itf.RAW[itf.valve_topic('nose')],
           _Pub(), 'pid_node/nose', dict, _Log(), state=state)  # no command: no state
    (data,) = pub.sent
    t_ns, values = itf.controller_state_raw('nose', (*safe.law.terms(), 'command_m',
                                                     'safe_position')).decode(data)
    assert t_ns == 7_000_000 and values[-2:] == (d.command_m, 0.0)

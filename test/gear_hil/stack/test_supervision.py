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

"""Node faults and supervision of a run: the plan, its events, the supervisor's pipes."""

import json
import sys

from gear_hil.contract.topics import ERROR, WARN
from gear_hil.stack import processes
from gear_hil.stack.faults import Scenario
from gear_hil.stack.supervision import (FaultPlan, last_error_line, ProcessEvent, recording,
                                        recording_segment_path, SimTime, Supervisor)
import pytest
import yaml


def test_last_error_line_of_a_log(tmp_path):
    log = tmp_path / 'plant_node.log'
    log.write_text('[INFO] [1.0] [plant_node]: peers connected\n'
                   '[ERROR] [2.0] [plant_node]: first\n'
                   '[ERROR] [3.5] [plant_node]: no valve command from pid for gear nose at '
                   'step 12 (t = 0.012 s) within 2 s\n[INFO] [4.0] [plant_node]: bye\n')
    assert last_error_line(log) == ('no valve command from pid for gear nose at step 12 '
                                    '(t = 0.012 s) within 2 s')
    assert last_error_line(tmp_path / 'none.log') == ''
    log.write_text('[INFO] [1.0] [plant_node]: fine\n')
    assert last_error_line(log) == ''


def test_sim_time_follows_clock_and_the_wall_while_the_plant_is_down():
    t = SimTime()
    assert t.now(100.0) is None            # no /clock yet: no fault is due
    t.on_clock(1.0)
    t.on_clock(0.9)                        # never backwards
    assert t.now(100.0) == 1.0
    t.master_lost(100.0)
    assert t.now(100.5) == pytest.approx(1.5)
    t.on_clock(1.0)                        # readings still in flight from the dead plant,
    t.on_clock(1.004)                      # even newer than the last one seen
    assert t.now(101.0) == pytest.approx(2.0)
    t.master_restarted(2.2)
    t.on_clock(2.0)                        # still the old plant's
    assert t.now(101.0) == pytest.approx(2.0)
    t.on_clock(2.2)                        # the restarted plant's first step
    assert t.now(200.0) == 2.2


def test_fault_plan_orders_faults_and_restarts_continue_the_run(tmp_path):
    scenario = Scenario.from_mapping({'faults': [
        {'node': 'pid_nose', 'action': 'restart', 'at_s': 2.0},
        {'node': 'pid_nose', 'action': 'kill', 'at_s': 1.0},
        {'node': 'plant_node', 'action': 'restart', 'at_s': 3.0}]})
    out = tmp_path / 'run.mcap'
    plan = FaultPlan(scenario, 0.002, out)
    assert plan.due(None) == [] and plan.due(0.99) == []
    assert [(f.node, f.action) for f in plan.due(2.5)] == [('pid_nose', 'kill'),
                                                           ('pid_nose', 'restart')]
    assert plan.will_restart('plant_node') and not plan.will_restart('pid_nose')
    # The restarted plant starts at the next whole step of the current time.
    assert plan.plant_start_s(3.0031) == pytest.approx(3.004)
    plan.record(ProcessEvent('recorder_node', 'killed', 2.5, -9), None)
    params = {'recorder_node': {'ros__parameters': {
        'output_path': str(out), 'expected_steps': 1500, 'run_config_json': '{"dt_s": 0.002}'}},
        'plant_node': {'ros__parameters': {'dt_s': 0.002}}}
    (tmp_path / 'run-2.mcap').write_bytes(b'taken')           # never overwritten
    file = plan.recorder_restart_params(params, tmp_path, 2.6)
    own = yaml.safe_load(file.read_text())['recorder_node']['ros__parameters']
    assert own['output_path'] == str(tmp_path / 'run-2-1.mcap') and own['expected_steps'] == 0
    story = json.loads(own['run_config_json'])
    assert story['dt_s'] == 0.002 and story['recording']['segment'] == 2
    assert story['recording']['previous'] == [str(out)]
    assert story['recording']['events'] == [{'node': 'recorder_node', 'event': 'killed',
                                             't_s': 2.5, 'code': -9}]
    assert plan.recordings == [out, tmp_path / 'run-2-1.mcap']
    assert recording_segment_path(out, 3) == tmp_path / 'run-3.mcap'


def test_no_scenario_plans_nothing(tmp_path):
    plan = FaultPlan(None, 0.001, tmp_path / 'r.mcap')
    assert not plan.pending and plan.due(100.0) == [] and plan.recordings == [tmp_path / 'r.mcap']


class _Reports:
    """Stands in for a Supervisor: keeps what is reported."""

    def __init__(self):
        self.sent = []

    def report(self, level, message, values=None, when=None):
        self.sent.append((level, message, values, when))


def test_planned_events_are_warnings_unplanned_ones_errors(tmp_path):
    plan, sup = FaultPlan(None, 0.001, tmp_path / 'r.mcap'), _Reports()
    plan.record(ProcessEvent('pid_nose', 'killed', 1.0, -9), sup)
    plan.record(ProcessEvent('recorder_node', 'restarted', 2.0), sup, when=bool)
    plan.record(ProcessEvent('runway_node', 'exited', None, 1, 'boom'), sup)
    plan.record(ProcessEvent('recorder_node', 'not_recording', 13.0), sup)
    assert sup.sent == [
        (WARN, 'pid_nose was killed (SIGKILL) at t = 1.000 s by the scenario',
         {'node': 'pid_nose', 'event': 'killed', 't_s': '1.000000', 'exit_code': -9}, None),
        (WARN, 'recorder_node restarted at t = 2.000 s',
         {'node': 'recorder_node', 'event': 'restarted', 't_s': '2.000000'}, bool),
        (ERROR, 'runway_node exited with code 1: boom',
         {'node': 'runway_node', 'event': 'exited', 't_s': '', 'exit_code': 1}, None),
        (ERROR, 'recorder_node was not recording yet at t = 13.000 s, when the run ended',
         {'node': 'recorder_node', 'event': 'not_recording', 't_s': '13.000000'}, None)]
    assert [e.kind for e in plan.events] == ['killed', 'restarted', 'exited', 'not_recording']


def test_a_recorder_is_recording_once_its_log_says_so(tmp_path):
    recorder = _ended(tmp_path, 'recorder_node', 0, '[INFO] [1.0] [recorder_node]: ready')
    assert not recording(recorder)
    recorder.log_path.write_text('[INFO] [2.0] [recorder_node]: recording to r.mcap '
                                 '(t = 0.002 s)\n')
    assert recording(recorder)
    recorder.log_path.unlink()
    assert not recording(recorder)                # no log (yet): not recording


def _ended(tmp_path, name, code, log=''):
    """Return a child ``name`` that wrote ``log`` and exited with ``code``, reaped."""
    child = processes.start(name, [sys.executable, '-c', f'print({log!r}); '
                                   f'raise SystemExit({code})'], tmp_path / f'{name}.log')
    assert child.wait() == code
    return child


@pytest.mark.parametrize('realtime, stepping, over', [
    (False, True, True), (True, False, True), (True, True, False)],
    ids=['lockstep', 'real-time-before-the-first-step', 'real-time-stepping'])
def test_an_unplanned_end_is_recorded_once_and_may_end_the_run(tmp_path, realtime, stepping,
                                                               over):
    plant = _ended(tmp_path, 'plant_node', 0,
                   '[INFO] [1.0] [plant_node]: peers connected' if stepping else '')
    current = {'plant_node': plant,
               'pid_nose': _ended(tmp_path, 'pid_nose', 1, '[ERROR] [2.0] [pid_nose]: boom'),
               'recorder_node': _ended(tmp_path, 'recorder_node', 0)}  # a clean end
    plan = FaultPlan(None, 0.001, tmp_path / 'r.mcap')
    assert plan.check_deaths(current, 2.5, None, realtime) is over
    assert plan.events == [ProcessEvent('pid_nose', 'exited', 2.5, 1, 'boom')]
    assert not plan.check_deaths(current, 3.0, None, realtime)  # accounted for already
    assert len(plan.events) == 1 and plant.pid not in plan.accounted


#: A supervisor node's stand-in: says the time and that the recorder matched it, then
#: writes each status line it gets to its log (stderr) until its input ends.
FAKE_SUPERVISOR = """
import sys
print('clock 1500000000')
print('clock -1')
print('matched 1', flush=True)
for line in sys.stdin:
    sys.stderr.write(line)
"""


def test_waiting_for_a_match_ends_when_the_supervisor_ends_unmatched(tmp_path):
    child = processes.start('supervisor', [sys.executable, '-c', 'print("clock 0")'],
                            tmp_path / 'supervisor.log', pipes=True)
    try:
        assert not Supervisor(child).wait_matched(600.0)  # woken by the closed pipe
    finally:
        assert child.end_input(60.0) == 0


def test_the_supervisor_pipes_carry_the_time_in_and_statuses_out(tmp_path):
    child = processes.start('supervisor', [sys.executable, '-c', FAKE_SUPERVISOR],
                            tmp_path / 'supervisor.log', pipes=True)
    try:
        sup = Supervisor(child)
        assert sup.wait_matched(60.0)
        assert sup.time.t_s == 1.5                # the negative reading is no time
        sup.report(WARN, 'pid_nose restarted', {'node': 'pid_nose'})
        due = []
        sup.report(ERROR, 'later', when=lambda: bool(due))  # queued, not yet due
        sup.flush()
        sup.report(WARN, 'due now', when=lambda: True)
    finally:
        assert child.end_input(60.0) == 0
    sent = [json.loads(line) for line in (tmp_path / 'supervisor.log').read_text().splitlines()]
    assert sent == [{'level': WARN, 'message': 'pid_nose restarted',
                     'values': {'node': 'pid_nose'}},
                    {'level': WARN, 'message': 'due now', 'values': {}}]
    sup.report(ERROR, 'gone')                     # the supervisor has ended: nothing raised

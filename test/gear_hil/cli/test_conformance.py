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

"""Tests of ``gear-hil conformance``: the kit against plant_node, its emulator, broken plants."""

import json
import os
from pathlib import Path
import sys

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[3]
RATE = 50.0  # little CPU: the suite shares two cores with other work
pytestmark = pytest.mark.slow  # starts the six-process stack

#: Checks of behaviour (not of this machine's timing): asserted on the real plant.
BEHAVIOUR = ('topic /clock', 'topic /gear/nose/strut', 'topic /gear/left_main/strut',
             'topic /gear/right_main/strut', 'topic /airframe/state', 'topic /airframe/accel',
             'topic /diagnostics', 'names and field lengths', 'stamps strictly increasing',
             'stamps on the step grid', 'finite values', 'response to a +valve step',
             'response to a -valve step', 'recovery when commands return',
             'diagnostics published')

#: A plant with two faults: stamps 1.5 ms off the step grid, and it holds the last valve
#: command for ever (no fallback). Otherwise it follows the contract (effort -K l|l|).
BROKEN_PLANT = """
import sys
from rclpy.node import Node

from gear_hil.contract import messages as itf
from gear_hil.nodes.runner import lean, run_node



DT = float(sys.argv[1])


class Broken(Node):
    def __init__(self, **kw):
        super().__init__('broken_plant', **lean(kw))
        pub = itf.publisher_factory(self, True)
        self.clock = pub(itf.CLOCK)
        self.struts = [pub(itf.strut_topic(g)) for g in itf.GEARS]
        self.state, self.accel, self.diag = (pub(itf.AIRFRAME_STATE), pub(itf.AIRFRAME_ACCEL),
                                             pub(itf.DIAGNOSTICS))
        self.cmd = [0.0, 0.0, 0.0]
        sub = itf.subscription_factory(self, True)
        for i, g in enumerate(itf.GEARS):
            sub(itf.valve_topic(g), lambda m, i=i, g=g: self.cmd.__setitem__(
                i, itf.valve_value(g, m)))
        self.k = -1
        self.create_timer(DT, self.tick)

    def tick(self):  # one step per timer tick (no catch-up: no bursts under load)
        self.k += 1
        t = itf.step_time_ns(self.k, DT) + 1_500_000
        self.clock.publish(itf.clock_msg(t))
        for i, g in enumerate(itf.GEARS):
            q = -2e10 * self.cmd[i] * abs(self.cmd[i])
            self.struts[i].publish(itf.strut_msg(g, t, 0.0, 0.0, q))
        self.state.publish(itf.airframe_state_msg(t, [0.0] * 6, [0.0] * 6))
        self.accel.publish(itf.accel_msg(t, 0.0, 0.0, 0.0))
        if self.k % int(round(1 / DT)) == 0:
            self.diag.publish(itf.diagnostics_msg(t, 'broken_plant', itf.OK, 'running'))


raise SystemExit(run_node(Broken))
"""


def _kit(gear_hil_cli, plant_cmd, *extra):
    # Limits of 0.3 s instead of 0.1 s: the kit's relay shares two cores with the suite
    # (the defaults are exercised on exact data in test/gear_hil/stack/test_conformance.py).
    proc = gear_hil_cli('conformance', '--plant', plant_cmd, '--rate', RATE, '--json',
                        '--quiet', '--domain-id', os.environ['ROS_DOMAIN_ID'],
                        '--response-time', 0.3, '--fallback-time', 0.3, *extra)
    assert proc.returncode in (0, 1), proc.stderr
    doc = json.loads(proc.stdout)
    assert doc['passed'] == (proc.returncode == 0)
    return proc, doc, {c['name']: c for c in doc['checks']}


PLANT = f'{sys.executable} -m gear_sim.node --ros-args'
#: The kit's relay is one more hop (a Python process) between controller and plant: on
#: this shared machine it is sometimes late by more than the plant's default 20 ms command
#: timeout, so the plant is given 100 ms (5 steps; its fallback still meets the limit).
PLANT_ARGS = (f'-p dt_s:={1 / RATE!r} -p duration_s:=60.0 -p realtime_priority:=0 '
              '-p command_timeout_s:=0.1')


def _assert_behaviour(checks):
    for name in BEHAVIOUR:
        assert checks[name]['passed'], (name, checks[name])


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_the_real_plant_node_passes_the_kit_at_500_hz(gear_hil_cli, conformance_passed):
    # The stack's rate, plant_node's defaults (SCHED_FIFO 50, 20 ms command timeout): every
    # check passes, the timing ones too (the kit's node runs under SCHED_FIFO as well),
    # unless the kit notes it was starved (then only its timing checks may fail).
    proc = gear_hil_cli('conformance', '--plant', f'{PLANT} -p realtime:=true -p dt_s:=0.002 '
                        '-p duration_s:=60.0', '--rate', 500, '--json', '--quiet',
                        '--domain-id', os.environ['ROS_DOMAIN_ID'])
    doc = json.loads(proc.stdout)
    checks = {c['name']: c for c in doc['checks']}
    assert proc.returncode == (0 if conformance_passed(doc) else 1), proc.stderr
    assert checks['rate /clock']['measured'].endswith('500.0 Hz by stamps')
    assert checks['fallback when commands are lost']['measured'].startswith('~0 N after')
    assert checks['fallback when commands are lost']['passed']
    assert 'safe position' in checks['command loss reported']['measured']
    seen = checks['diagnostics published']['measured']  # the plant's statuses, not the kit's
    assert seen.endswith('statuses from plant_node: step loop'), seen
    assert set(doc['exit_codes']) == {'plant', 'conformance', 'pid_nose', 'pid_left_main',
                                      'pid_right_main', 'runway_node'}


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_the_hardware_emulator_passes_the_kit(gear_hil_cli):
    emulator = ROOT / 'config' / 'emulator.yaml'
    proc, doc, checks = _kit(gear_hil_cli, f'{PLANT} --params-file {emulator} {PLANT_ARGS}')
    _assert_behaviour(checks)
    for name in ('fallback when commands are lost', 'command loss reported'):
        assert checks[name]['passed'], (name, checks[name])


@pytest.mark.realtime  # timing matters: make test runs it alone
@pytest.mark.parametrize('controller, imu', [('compensated-skyhook', True), ('lqr', False)])
def test_the_kit_runs_other_laws_with_and_without_the_imu(gear_hil_cli, tmp_path, controller,
                                                          imu):
    # With publish_imu the IMU is checked; without, the bridge passes (the IMU is optional)
    # with a law that does not need it. lqr: one central node, its parameters from a file.
    plant = f'{PLANT} -p realtime:=true -p publish_imu:={str(imu).lower()} {PLANT_ARGS}'
    law = ['--controller', controller]
    if controller == 'lqr':
        (tmp_path / 'lqr.yaml').write_text('gain_margin: 1.5\n')
        law += ['--controller-params', tmp_path / 'lqr.yaml']
    proc, doc, checks = _kit(gear_hil_cli, plant, *law)
    _assert_behaviour(checks)
    got = checks['airframe IMU (v1.1, optional)']
    assert got['passed'], got
    if imu:
        assert got['measured'].count('% paired') == 3 and 'median z 9.8' in got['measured']
    else:
        assert got['measured'].startswith('not published')
    gears = ('nose', 'left_main', 'right_main')
    names = ['central_controller'] if controller == 'lqr' else [f'pid_{g}' for g in gears]
    assert set(doc['exit_codes']) == {'plant', 'conformance', 'runway_node', *names}
    assert all(doc['exit_codes'][n] == 0 for n in names) and not doc['notes']
    if controller == 'lqr':  # the file's value reached the kit's controller
        given = yaml.safe_load((Path(doc['logs']) / 'controllers.yaml').read_text())
        assert given['central_controller']['ros__parameters']['law']['gain_margin'] == 1.5


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_a_law_that_needs_the_imu_refuses_to_run_on_a_bridge_without_one(gear_hil_cli):
    # Each controller sees the strut samples come for safety.imu_wait_s (2 s) with nothing
    # publishing its IMU topic: it logs why and exits with code 2, and the kit says so.
    plant = f'{PLANT} -p realtime:=true -p publish_imu:=false {PLANT_ARGS}'
    proc, doc, checks = _kit(gear_hil_cli, plant, '--controller', 'compensated-skyhook')
    assert proc.returncode == 1 and not doc['passed']
    gears = ('nose', 'left_main', 'right_main')
    for g in gears:
        assert doc['exit_codes'][f'pid_{g}'] == 2
        log = (Path(doc['logs']) / f'pid_{g}.log').read_text()
        assert f"cannot run: 'compensated-skyhook' needs the airframe IMU, and nothing " \
            f'publishes /gear/{g}/imu' in log
    notes = [n for n in doc['notes'] if 'exited by itself with code 2' in n]
    assert len(notes) == 3 and all("'compensated-skyhook' needs the airframe IMU" in n
                                   for n in notes)
    assert 'the kit stopped early: every controller had exited by itself' in doc['notes']


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_a_broken_plant_fails_the_right_named_checks(gear_hil_cli, tmp_path):
    script = tmp_path / 'broken_plant.py'
    script.write_text(BROKEN_PLANT)
    out = tmp_path / 'report.json'
    proc, doc, checks = _kit(gear_hil_cli, f'{sys.executable} {script} {1 / RATE!r}', '--out',
                             out)
    assert proc.returncode == 1
    assert not checks['stamps on the step grid']['passed']
    assert '1500000 ns off' in checks['stamps on the step grid']['measured']
    assert not checks['fallback when commands are lost']['passed']
    # What it does right, the kit says so: the contract's topics and the valve response.
    for name in ('topic /gear/left_main/strut', 'stamps strictly increasing', 'finite values',
                 'response to a +valve step', 'response to a -valve step'):
        assert checks[name]['passed'], (name, checks[name])
    assert json.loads(out.read_text())['checks'] == doc['checks']
    again = gear_hil_cli('conformance', '--plant', 'true', '--out', out)  # never overwritten
    assert again.returncode == 2 and 'exists' in again.stderr
    assert json.loads(out.read_text())['checks'] == doc['checks']


@pytest.mark.parametrize('args, needle', [
    (['--plant', 'no-such-plant-xyz --flag'], '--plant: command not found: no-such-plant-xyz'),
    (['--plant', ''], '--plant: empty command'),
    (['--plant', 'python "unclosed'], '--plant: cannot split'),
    (['--plant', 'true', '--duration', '2'], '--duration: must be >= 4.5'),
    (['--plant', 'true', '--rate', '0'], '--rate: must be >= 1'),
    (['--plant', 'true', '--step', '-0.001'], '--step: must be > 0'),
    (['--plant', 'true', '--domain-id', '999'], '--domain-id: must be an integer in 0..232'),
    (['--plant', 'true', '--rate', 'fast'], "invalid float value: 'fast'"),
    (['--plant', 'true', '--gear', 'tail'], "invalid choice: 'tail'"),
    (['--plant', 'true', '--lifecycle', 'my bridge'],
     "--lifecycle: not a ROS node name: 'my bridge'"),
    (['--duration', '5'], 'the following arguments are required: --plant'),
    (['--plant', 'true', '--controller-params', 'x.yaml'], '--controller-params needs --'),
    (['--plant', 'true', '--controller', 'no-such-law'], "unknown controller 'no-such-law'"),
])
def test_bad_input_exits_2_with_one_line(gear_hil_cli, args, needle):
    proc = gear_hil_cli('conformance', *args, timeout=60)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('gear-hil: error: ')
    assert needle in lines[0]
    assert proc.stdout == ''


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_a_plant_that_exits_at_once_fails_and_says_so(gear_hil_cli):
    proc = gear_hil_cli('conformance', '--plant', 'false', '--quiet', '--domain-id',
                        os.environ['ROS_DOMAIN_ID'])
    assert proc.returncode == 1, proc.stderr
    # Every check fails but the optional IMU's, which nothing published passes.
    assert '1/23 checks passed: FAIL' in proc.stdout
    assert 'the plant exited by itself, before the kit had finished, with code 1' in proc.stdout

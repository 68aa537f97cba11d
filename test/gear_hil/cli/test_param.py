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

"""Tests of ``gear-hil param``: list, get and set a running node's parameters."""

import os
from pathlib import Path
import signal
import subprocess
import sys

from gear_hil.cli.main import main
import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize('argv, needle', [
    (['param', 'get', 'pid_nose'], 'param get takes NODE NAME'),
    (['param', 'set', 'pid_nose', 'pid.gains.kp'], 'param set takes NODE NAME VALUE'),
    (['param', 'set', 'pid_nose', 'a', '1', 'b'], 'NAME VALUE [NAME VALUE ...]'),
    (['param', 'set', 'pid_nose', 'a', '1', 'a', '2'], 'param set: a given twice'),
    (['param', 'set', 'pid_nose', 'a', str(2 ** 64)], 'beyond the 64 bits'),  # no node asked
    (['param', 'list', 'pid_nose', 'x'], 'param list takes NODE'),
    (['param', 'list', 'pid_nose', '--timeout', '0'], '--timeout: must be > 0'),
    (['param', 'list', 'pid_nose', '--domain-id', '300'], '--domain-id'),
    (['param', 'describe', 'pid_nose'], 'invalid choice'),
])
def test_bad_arguments_exit_2_with_one_line(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count('\n') == 1, err


def _call(capsys, *args):
    code = main(['param', '--timeout', '20', *args])  # options first: -- may follow
    said = capsys.readouterr()
    return code, said.out, said.err


@pytest.mark.ros
def test_param_lists_gets_and_sets_a_running_node_and_refuses_in_one_line(capsys):
    node = subprocess.Popen([sys.executable, '-m', 'gear_control.node', '--ros-args', '-r',
                             '__node:=pid_cli', '-p', 'gear:=nose'], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        code, out, _ = _call(capsys, 'list', 'pid_cli', '--writable')
        assert code == 0 and out.split() == ['pid.gains.kd_s', 'pid.gains.ki_per_s',
                                             'pid.gains.kp', 'pid.output_limit_m']
        assert _call(capsys, 'get', '/pid_cli', 'pid.gains.kp') == (
            0, 'Double value is: 0.1\n', '')
        # As ros2 param set parses it (YAML); an integer for a double is taken as one.
        assert _call(capsys, 'set', 'pid_cli', 'pid.gains.kd_s', '0') == (
            0, 'Set parameter successful\n', '')
        # Several at once: one atomic request (one change, one /diagnostics status).
        assert _call(capsys, 'set', 'pid_cli', 'pid.gains.kp', '0.3',
                     'pid.gains.ki_per_s', '2.5') == (0, 'Set parameter successful\n', '')
        assert _call(capsys, 'get', 'pid_cli', 'pid.gains.ki_per_s') == (
            0, 'Double value is: 2.5\n', '')
        for args, line in [
                (('dt_s', '0.002'), 'parameter dt_s of node /pid_cli is read-only'),
                (('nope', '1'), 'unknown parameter nope of node /pid_cli'),
                (('pid.gains.kp', 'fast'), 'node /pid_cli refused pid.gains.kp = fast: Wrong '
                 "parameter type, expected 'Type.DOUBLE' got 'Type.STRING'"),
                (('pid.gains.kp', '@1'), 'node /pid_cli refused pid.gains.kp = @1: Wrong '
                 "parameter type, expected 'Type.DOUBLE' got 'Type.STRING'"),
                (('--', 'pid.gains.kd_s', '-1e-3'), 'node /pid_cli refused pid.gains.kd_s = '
                 '-1e-3: Parameter pid.gains.kd_s out of range Min: 0.0, Max: inf, value: '
                 '-0.001'),  # a negative value after --: parsed, then rclpy's range
                (('pid.gains.kp', '0.5', 'pid.output_limit_m', '0'), 'node /pid_cli refused the '
                 'set (pid.gains.kp = 0.5, pid.output_limit_m = 0), none taken: '
                 'pid.output_limit_m: must be > 0, got 0.0')]:
            assert _call(capsys, 'set', 'pid_cli', *args) == (2, '', f'gear-hil: error: {line}\n')
        code = main(['param', 'get', 'pid_nobody', 'x', '--timeout', '0.5'])
        err = capsys.readouterr().err
        assert code == 2 and err == ('gear-hil: error: unknown node /pid_nobody: not found in '
                                     f'ROS domain {os.environ["ROS_DOMAIN_ID"]} within 0.5 s\n')
    finally:
        node.send_signal(signal.SIGINT)
        log, _ = node.communicate(timeout=60)
    assert node.returncode == 0, log
    # The node took the set (its log line; the refusals changed nothing).
    assert 'parameters set after t = 0 s: pid.gains.kd_s: 0.0025 -> 0.0' in log, log
    assert ('parameters set after t = 0 s: pid.gains.kp: 0.1 -> 0.3, pid.gains.ki_per_s: '
            '1.0 -> 2.5') in log, log
    assert log.count('parameters set after') == 2, log

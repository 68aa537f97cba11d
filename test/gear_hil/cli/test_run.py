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

"""Tests of ``gear-hil run`` (gear_hil.cli.run): option checks before any process starts.

The distributed runs themselves are tested end to end in test/gear_hil/stack/test_run.py.
"""

import pytest


@pytest.mark.parametrize('flags, needle', [
    (['--rate', '0'], '--rate: must be > 0, got 0'),
    (['--domain-id', '999'], '--domain-id: must be an integer in 0..232'),
    (['--controller-timeout', '0'], '--controller-timeout: must be > 0, got 0.0'),
    (['--cpu-dma-latency-us', '-5'], '--cpu-dma-latency-us: must be >= -1, got -5'),
    (['--cpu-layout', 'tight'], "--cpu-layout: invalid choice: 'tight'"),
])
def test_bad_options_exit_2_and_write_nothing(one_line_error, tmp_path, flags, needle):
    one_line_error(['run', '--duration', '1', '--settle', '0', '--out', tmp_path / 'r.mcap',
                    *flags], needle)
    assert list(tmp_path.iterdir()) == []


def test_the_options_parse_to_the_run_defaults():
    from gear_hil.cli.main import build_parser

    args = build_parser().parse_args(['run'])
    assert (args.mode, args.cpu_layout, args.cpu_dma_latency_us) == ('active', 'none', -1)
    assert args.duration == 30.0 and args.settle == 5.0 and args.dt == 0.001
    assert args.profile is None and args.bump is None and not args.realtime
    assert args.controller_state is True  # the controllers publish it (contract v1.2)
    assert build_parser().parse_args(['run', '--no-controller-state']).controller_state is False


@pytest.mark.parametrize('fault, law, needle', [
    ('{node: pid_nose, action: kill, at_s: 0.5}', 'lqr',
     '--scenario: pid_nose is not a process of this run (law lqr: runway_node, plant_node, '
     'central_controller, recorder_node)'),
    ('{node: central_controller, action: kill, at_s: 0.5}', 'pid',
     '--scenario: central_controller is not a process of this run (law pid: '),
    ('{topic: /gear/nose/imu, action: drop, start_s: 0.5}', 'lqr',
     '--scenario: /gear/nose/imu is not published in this run: the law lqr does not need the '
     'airframe IMU'),
    ('{topic: /gear/nose/imu, action: drop, start_s: 0.5}', 'pid',
     '--scenario: /gear/nose/imu is not published in this run: the law pid does not need'),
])
def test_a_fault_the_run_cannot_have_is_refused_before_anything_starts(
        one_line_error, tmp_path, fault, law, needle):
    scenario = tmp_path / 'faults.yaml'
    scenario.write_text(f'faults:\n  - {fault}\n')
    one_line_error(['run', '--duration', '1', '--settle', '0', '--controller', law,
                    '--scenario', scenario, '--out', tmp_path / 'r.mcap'], needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['faults.yaml']


def test_the_live_view_is_off_and_on_localhost_8765_by_default():
    from gear_hil.cli.main import build_parser

    args = build_parser().parse_args(['run'])
    assert (args.live, args.live_host, args.live_port) == (False, '127.0.0.1', 8765)


@pytest.mark.parametrize('port, needle', [
    (0, '--live-port: must be in 1..65535, got 0'),
    (70000, '--live-port: must be in 1..65535, got 70000'),
])
def test_a_bad_live_port_exits_2_and_writes_nothing(one_line_error, tmp_path, port, needle):
    one_line_error(['run', '--duration', '1', '--settle', '0', '--out', tmp_path / 'r.mcap',
                    '--live', '--live-port', port], needle)
    assert list(tmp_path.iterdir()) == []


def test_a_live_port_in_use_exits_2_before_anything_starts(one_line_error, tmp_path):
    import socket

    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        port = busy.getsockname()[1]
        one_line_error(['run', '--duration', '1', '--settle', '0', '--out', tmp_path / 'r.mcap',
                        '--live', '--live-port', port],
                       f'--live-port: cannot listen on 127.0.0.1:{port} (Address already in '
                       'use); choose another port')
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize('env, flags, needle', [
    ({}, ['--part', 'rig'], '--part: ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST and '
     'ROS_STATIC_PEERS is empty: the other machine is never found'),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_DOMAIN_ID': ''},
     ['--part', 'controllers'], '--part: give --domain-id (or ROS_DOMAIN_ID), the same on both'),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_DOMAIN_ID': 'x'},
     ['--part', 'controllers'], "ROS_DOMAIN_ID: must be an integer, got 'x'"),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}, ['--part', 'rig', '--out', 'r.mcap'],
     '--out: the recorder runs on the controllers side; give --out to --part controllers'),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'},
     ['--part', 'controllers', '--scenario', 'faults.yaml'],
     '--scenario: not with --part; node faults need every process in one gear-hil run'),
    ({}, ['--part', 'plant'], "--part: invalid choice: 'plant'"),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}, ['--part', 'rig', '--live'],
     '--live: live_node runs on the controllers side, with the recorder; give --live to '
     '--part controllers'),
])
def test_a_side_of_a_run_across_machines_is_checked_before_anything_starts(
        one_line_error, tmp_path, monkeypatch, env, flags, needle):
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    monkeypatch.chdir(tmp_path)
    one_line_error(['run', '--duration', '1', '--settle', '0', *flags], needle)
    assert list(tmp_path.iterdir()) == []

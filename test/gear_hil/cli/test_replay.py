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

"""Tests of ``gear-hil replay``: recorded strut data drives the real controllers open loop."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from gear_hil.bag.reader import read_run
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.contract.topics import strut_topic, valve_topic
import pytest
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.slow  # starts the six-process stack

ROOT = Path(__file__).resolve().parents[3]
DT = 0.002


@pytest.fixture(scope='module')
def recording(gear_hil_cli, tmp_path_factory):
    # A lockstep run of the real nodes: the recorded strut messages are exactly the
    # controllers' inputs (simulate --out recomputes the struts from the airframe state,
    # which can differ from the controller's input in the last bit).
    path = tmp_path_factory.mktemp('replay') / 'run.mcap'
    proc = gear_hil_cli('run', '--duration', 1, '--dt', DT, '--settle', 0, '--out', path,
                        '--domain-id', os.environ['ROS_DOMAIN_ID'], '--quiet', timeout=180)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return path


def _stop(p):
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_replayed_struts_make_the_controllers_repeat_the_recorded_commands(
        gear_hil_cli, recording, ros):
    rec = read_run(recording)
    expected = {g: [(itf.from_stamp(m.header.stamp), m.position[0])
                    for m in rec.decode(valve_topic(g))] for g in GEARS}
    assert all(len(v) == 500 for v in expected.values())
    assert len({v for _, v in expected['left_main']}) > 10  # the PID really acts
    got = {g: [] for g in GEARS}
    node = ros.peer('replay_check')
    subs = [node.create_subscription(
        JointState, valve_topic(g),
        lambda m, g=g: got[g].append((itf.from_stamp(m.header.stamp), m.position[0])),
        itf.LOCKSTEP_QOS) for g in GEARS]
    pids = [subprocess.Popen(
        [sys.executable, '-m', 'gear_control.node', '--ros-args', '-r', f'__node:=pid_{g}',
         '-p', f'gear:={g}', '-p', f'dt_s:={DT}'], cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True) for g in GEARS]
    try:
        assert ros.spin_until(lambda: all(s.get_publisher_count() >= 1 for s in subs), 30)
        proc = gear_hil_cli('replay', recording, '--topics', *(strut_topic(g) for g in GEARS),
                            '--quiet', '--wait', 30)
        assert proc.returncode == 0, proc.stderr
        assert 'replayed 1500 messages on 3 topics' in proc.stdout
        ros.spin_until(lambda: all(len(got[g]) >= 500 for g in GEARS), 30)
    finally:
        for p in pids:
            _stop(p)
    for g in GEARS:
        assert got[g] == expected[g], g  # bit for bit: same samples, same PID


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_replay_paces_on_the_recorded_timing(gear_hil_cli, recording, ros):
    # 1 s of recording at speed 2: 0.5 s of offsets; sent all at once they arrive in far less.
    arrivals = []
    node = ros.peer('replay_timing')
    node.create_subscription(JointState, strut_topic('nose'),
                             lambda m: arrivals.append((time.monotonic(),
                                                        itf.from_stamp(m.header.stamp))),
                             itf.LOCKSTEP_QOS)
    result = {}
    th = threading.Thread(target=lambda: result.setdefault('proc', gear_hil_cli(
        'replay', recording, '--topics', strut_topic('nose'), '--speed', 2, '--quiet',
        '--wait', 30)))
    th.start()
    while th.is_alive():
        ros.executor.spin_once(timeout_sec=0.005)
    th.join()
    ros.spin_until(lambda: len(arrivals) >= 500, 10)
    assert result['proc'].returncode == 0, result['proc'].stderr
    stamps = [s for _, s in arrivals]
    assert len(stamps) == 500 and stamps == sorted(stamps)
    assert arrivals[-1][0] - arrivals[0][0] >= 0.45


def test_loop_replays_again_until_ctrl_c(recording, ros):
    seen = []
    node = ros.peer('replay_loop')
    node.create_subscription(JointState, strut_topic('nose'),
                             lambda m: seen.append(itf.from_stamp(m.header.stamp)),
                             itf.LOCKSTEP_QOS)
    p = subprocess.Popen([sys.executable, '-m', 'gear_hil.cli.main', 'replay', str(recording),
                          '--topics', strut_topic('nose'), '--speed', '4', '--loop',
                          '--quiet', '--wait', '30'], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert ros.spin_until(lambda: len(seen) > 700, 60)  # past the end: again
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    finally:
        _stop(p)
    assert p.returncode == 130 and err.strip() == 'gear-hil: interrupted'
    assert seen[:500] == seen[500:1000] if len(seen) >= 1000 else seen[500] == seen[0]


def test_unknown_topic_exits_2_naming_it_and_listing_the_file(gear_hil_cli, recording):
    proc = gear_hil_cli('replay', recording, '--topics', '/gear/tail/strut', '--wait', 0)
    assert proc.returncode == 2
    line = proc.stderr.strip()
    assert line.startswith('gear-hil: error: unknown topic /gear/tail/strut')
    assert '/gear/nose/strut' in line and '/runway/excitation' in line
    assert 'Traceback' not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize('content, expect', [
    (b'not an mcap at all', 'not an MCAP file'),
    (None, 'no such file'),
])
def test_bad_file_exits_2_in_one_line(gear_hil_cli, tmp_path, content, expect):
    path = tmp_path / 'bad.mcap'
    if content is not None:
        path.write_bytes(content)
    proc = gear_hil_cli('replay', path, '--wait', 0)
    assert proc.returncode == 2
    assert expect in proc.stderr and 'Traceback' not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_bad_speed_or_domain_exits_2(gear_hil_cli, recording):
    proc = gear_hil_cli('replay', recording, '--speed', 0, '--wait', 0)
    assert proc.returncode == 2 and '--speed' in proc.stderr
    proc = gear_hil_cli('replay', recording, '--domain-id', 233, '--wait', 0)
    assert proc.returncode == 2 and '--domain-id: must be an integer in 0..232' in proc.stderr


@pytest.mark.parametrize('domain', ['abc', '500'])
def test_a_bad_ros_domain_id_in_the_environment_exits_2_in_one_line(gear_hil_cli, tmp_path,
                                                                    domain):
    proc = gear_hil_cli('replay', tmp_path / 'any.mcap', '--wait', 0,
                        env={'ROS_DOMAIN_ID': domain})
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith('gear-hil: error: ROS_DOMAIN_ID: must be an integer')
    assert 'Traceback' not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    # --domain-id replaces the environment's value: the file is the next problem
    proc = gear_hil_cli('replay', tmp_path / 'any.mcap', '--wait', 0, '--domain-id', 1,
                        env={'ROS_DOMAIN_ID': domain})
    assert proc.returncode == 2 and 'no such file' in proc.stderr, proc.stderr


def test_rcl_refusing_to_start_exits_2_in_one_line(gear_hil_cli, recording, tmp_path):
    # security enforced without a keystore: rclpy.init raises RCLError
    proc = gear_hil_cli('replay', recording, '--wait', 0, '--quiet', env={
        'ROS_SECURITY_ENABLE': 'true', 'ROS_SECURITY_STRATEGY': 'Enforce',
        'ROS_SECURITY_KEYSTORE': str(tmp_path / 'no-keystore')})
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith('gear-hil: error: cannot start ROS: '), proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert 'Traceback' not in proc.stderr and 'replayed' not in proc.stdout


def test_replay_command_is_wired_in_the_cli():
    from gear_hil.cli import replay
    from gear_hil.cli.main import build_parser, VERBS

    assert VERBS['replay'] is replay
    args = build_parser().parse_args(['replay', 'x.mcap', '--topics', '/a', '/b', '--loop'])
    assert args.topics == ['/a', '/b'] and args.loop and args.speed == 1.0
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'

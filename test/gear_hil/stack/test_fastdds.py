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

"""The DDS environment of the run's children: domain, localhost discovery, Fast DDS profile."""

from pathlib import Path

from gear_hil.stack.fastdds import (discovery_problem, fastdds_env,
                                    isolated_env, LEASE_S, NACK_SUPPRESSION_S, network_env,
                                    profile_xml, restart_participant_id,
                                    RESTART_PARTICIPANT_IDS)
import pytest


def test_isolated_env_of_the_children(monkeypatch):
    monkeypatch.delenv('OPENBLAS_NUM_THREADS', raising=False)
    env = isolated_env(7)
    assert (env['ROS_DOMAIN_ID'], env['ROS_AUTOMATIC_DISCOVERY_RANGE']) == ('7', 'LOCALHOST')
    assert env['PYTHONUNBUFFERED'] == '1' and env['OPENBLAS_NUM_THREADS'] == '1'
    assert 1 <= int(isolated_env(None)['ROS_DOMAIN_ID']) <= 101
    monkeypatch.setenv('OPENBLAS_NUM_THREADS', '4')
    assert isolated_env(7)['OPENBLAS_NUM_THREADS'] == '4'  # the caller's choice stands


def test_one_side_of_a_run_across_machines_keeps_the_shells_discovery(monkeypatch):
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')
    monkeypatch.setenv('ROS_STATIC_PEERS', '10.0.0.2')
    env = network_env(42)
    assert (env['ROS_DOMAIN_ID'], env['ROS_AUTOMATIC_DISCOVERY_RANGE'],
            env['ROS_STATIC_PEERS'], env['PYTHONUNBUFFERED']) == ('42', 'SUBNET', '10.0.0.2', '1')


@pytest.mark.parametrize('scope, peers, reaches', [
    ('SUBNET', '', True), ('subnet', '', True), ('SYSTEM_DEFAULT', '', True),
    ('LOCALHOST', '10.0.0.2', True), ('', '10.0.0.2;10.0.0.3', True),
    ('LOCALHOST', '', False), ('', '', False), ('OFF', '10.0.0.2', False), ('OFF', '', False),
])
def test_discovery_that_cannot_reach_another_machine_is_named(scope, peers, reaches):
    problem = discovery_problem({'ROS_AUTOMATIC_DISCOVERY_RANGE': scope,
                                 'ROS_STATIC_PEERS': peers})
    assert (problem is None) == reaches
    if not reaches:
        assert 'set ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, or ROS_STATIC_PEERS' in problem
        assert (scope.upper() or 'unset (LOCALHOST)') in problem
    assert discovery_problem({}) is not None  # unset: gear_hil's nodes stay on LOCALHOST


def test_children_get_a_short_lease_and_restarts_an_id_of_their_own(tmp_path):
    env = fastdds_env({'ROS_DOMAIN_ID': '7'}, tmp_path)
    profile = Path(env['FASTRTPS_DEFAULT_PROFILES_FILE']).read_text()
    assert f'<leaseDuration><sec>{int(LEASE_S)}</sec>' in profile and LEASE_S < 20.0
    assert 'participantID' not in profile and env['ROS_DOMAIN_ID'] == '7'
    # Every reliable writer: early NACKs suppressed 10 ms; Fast DDS's own heartbeat (3 s).
    assert NACK_SUPPRESSION_S == 0.010 and 'heartbeatPeriod' not in profile
    writer = profile[profile.index('<data_writer'):profile.index('</data_writer>')]
    assert 'is_default_profile="true"' in writer
    assert '<nackSupressionDuration><sec>0</sec><nanosec>10000000</nanosec>' in writer
    assert 'data_writer' not in profile_xml(writer_times=())  # Fast DDS's defaults
    env = fastdds_env({}, tmp_path, RESTART_PARTICIPANT_IDS[0])
    profile = Path(env['FASTRTPS_DEFAULT_PROFILES_FILE']).read_text()
    assert '<participantID>20</participantID>' in profile and '<leaseDuration>' in profile
    # Inside the ids localhost discovery probes, above those of the run's first processes.
    assert RESTART_PARTICIPANT_IDS[0] > 9 and RESTART_PARTICIPANT_IDS[-1] < 32
    mine = {'FASTRTPS_DEFAULT_PROFILES_FILE': '/etc/my.xml'}
    assert fastdds_env(mine, tmp_path, 21) == mine          # the user's profile is kept


def test_each_restart_takes_the_next_id_and_wraps_after_the_last():
    ids = [restart_participant_id(n) for n in range(1, 2 * len(RESTART_PARTICIPANT_IDS) + 1)]
    assert ids[:3] == [20, 21, 22] and ids[11] == 31
    assert ids == list(RESTART_PARTICIPANT_IDS) * 2


def test_a_profile_is_written_once_per_id(tmp_path):
    path = Path(fastdds_env({}, tmp_path, 22)['FASTRTPS_DEFAULT_PROFILES_FILE'])
    assert path == tmp_path / 'fastdds-22.xml'
    path.write_text('kept')                                   # an existing file is reused
    assert fastdds_env({}, tmp_path, 22)['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(path)
    assert path.read_text() == 'kept'


def _with_profile(env: dict) -> str:
    """Start a node with a publisher under ``env``; return its output (it must print ok)."""
    import subprocess
    import sys

    code = ('import rclpy\nfrom sensor_msgs.msg import JointState\nrclpy.init()\n'
            'n = rclpy.create_node("profile_check")\n'
            'n.create_publisher(JointState, "/profile_check", 10)\n'
            'n.destroy_node()\nrclpy.shutdown()\nprint("ok")')
    proc = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.splitlines()[-1:] == ['ok'], proc.stderr
    return proc.stdout + proc.stderr


@pytest.mark.ros
def test_fast_dds_parses_the_profile_without_an_error(tmp_path):
    import os

    env = fastdds_env(isolated_env(int(os.environ['ROS_DOMAIN_ID'])), tmp_path)
    assert 'XMLPARSER' not in _with_profile(env)  # a bad tag is logged so
    # ... as a misspelled writer time shows (Fast DDS's own spelling is "Supression").
    path = Path(env['FASTRTPS_DEFAULT_PROFILES_FILE'])
    path.write_text(path.read_text().replace('nackSupression', 'nackSuppression'))
    assert 'XMLPARSER' in _with_profile(env)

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

"""Tests of gear_hil.contract.topics: the names and types of interface contract v1."""

import os
from pathlib import Path
import subprocess
import sys

from gear_hil.contract import topics
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
GEARS = ('nose', 'left_main', 'right_main')
JOINT_STATE = 'sensor_msgs/msg/JointState'
#: Contract v1, written out by hand: topic -> ROS type.
CONTRACT_V1 = {
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/runway/excitation': JOINT_STATE,
    '/gear/nose/strut': JOINT_STATE,
    '/gear/left_main/strut': JOINT_STATE,
    '/gear/right_main/strut': JOINT_STATE,
    '/gear/nose/valve_cmd': JOINT_STATE,
    '/gear/left_main/valve_cmd': JOINT_STATE,
    '/gear/right_main/valve_cmd': JOINT_STATE,
    '/airframe/state': JOINT_STATE,
    '/airframe/accel': 'geometry_msgs/msg/AccelStamped',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
#: Contract v1.1 adds the airframe IMU, one topic per gear.
CONTRACT_V1_1 = {**CONTRACT_V1, **{f'/gear/{g}/imu': 'sensor_msgs/msg/Imu' for g in GEARS}}
#: Contract v1.2 adds the controller state, one topic per gear.
CONTRACT_V1_2 = {**CONTRACT_V1_1, **{f'/gear/{g}/controller_state': 'sensor_msgs/msg/JointState'
                                     for g in GEARS}}
#: Top-level modules that a pure module must not load.
ROS_MODULES = ('rclpy', 'rosidl_runtime_py', 'rosidl_parser', 'std_msgs', 'sensor_msgs',
               'geometry_msgs', 'rosgraph_msgs', 'diagnostic_msgs', 'builtin_interfaces')


def test_version_is_1_2():
    assert topics.VERSION == '1.2'


def test_the_safe_valve_position_is_the_neutral_spool():
    assert topics.SAFE_VALVE_M == 0.0 and isinstance(topics.SAFE_VALVE_M, float)
    assert 'SAFE_VALVE_M' in topics.__all__


def test_fixed_topic_names():
    assert topics.RUNWAY == '/runway/excitation'
    assert topics.AIRFRAME_STATE == '/airframe/state'
    assert topics.AIRFRAME_ACCEL == '/airframe/accel'
    assert topics.CLOCK == '/clock'
    assert topics.DIAGNOSTICS == '/diagnostics'


def test_gears_are_the_three_contract_gears_in_order():
    assert tuple(topics.GEARS) == GEARS


@pytest.mark.parametrize('gear', GEARS)
def test_per_gear_topic_names(gear):
    assert topics.strut_topic(gear) == f'/gear/{gear}/strut'
    assert topics.valve_topic(gear) == f'/gear/{gear}/valve_cmd'
    assert topics.imu_topic(gear) == f'/gear/{gear}/imu'
    assert topics.imu_frame(gear) == f'{gear}_attachment'
    assert topics.controller_state_topic(gear) == f'/gear/{gear}/controller_state'


def test_topics_table_is_exactly_contract_v1_2():
    assert topics.TOPICS == CONTRACT_V1_2
    assert len(topics.TOPICS) == 17
    assert topics.IMU_TOPICS == tuple(f'/gear/{g}/imu' for g in GEARS)
    assert topics.CONTROLLER_STATE_TOPICS == tuple(f'/gear/{g}/controller_state' for g in GEARS)


@pytest.mark.parametrize('topic', sorted(CONTRACT_V1_2))
def test_each_topic_has_its_contract_type(topic):
    assert topics.TOPICS[topic] == CONTRACT_V1_2[topic]


def test_the_imu_carries_specific_force_and_reads_back_the_attachment_acceleration():
    g = topics.STANDARD_GRAVITY_M_PER_S2
    assert g == 9.80665
    assert topics.imu_specific_force(0.0) == g  # at rest: +g up (REP 145)
    assert topics.imu_accel(g) == 0.0
    a = np.array([-3.0, 0.1, 12.5])
    assert np.array_equal(topics.imu_accel(topics.imu_specific_force(a)), (a + g) - g)
    assert np.allclose(topics.imu_accel(topics.imu_specific_force(a)), a, rtol=0, atol=2e-15)


def test_step_topics_are_all_but_diagnostics_and_the_optional_ones_in_table_order():
    assert topics.DIAGNOSTICS not in topics.STEP_TOPICS
    assert set(topics.STEP_TOPICS) == set(CONTRACT_V1) - {'/diagnostics'}
    assert len(topics.STEP_TOPICS) == len(set(topics.STEP_TOPICS)) == 10
    assert list(topics.STEP_TOPICS) == [t for t in topics.TOPICS if t != '/diagnostics'
                                        and t not in topics.IMU_TOPICS
                                        and t not in topics.CONTROLLER_STATE_TOPICS]
    assert isinstance(topics.STEP_TOPICS, tuple)


@pytest.mark.parametrize('bad', ['tail', 'Nose', 'left', '', 'nose '])
@pytest.mark.parametrize('func', [topics.strut_topic, topics.valve_topic, topics.imu_topic,
                                  topics.imu_frame, topics.controller_state_topic])
def test_unknown_gear_raises_value_error_naming_it(func, bad):
    with pytest.raises(ValueError, match='unknown gear') as err:
        func(bad)
    assert repr(bad) in str(err.value)
    assert 'nose, left_main, right_main' in str(err.value)


@pytest.mark.parametrize('module', ['gear_hil.contract.topics', 'gear_hil.analysis.signals'])
def test_importing_pure_modules_loads_no_rclpy(module):
    code = (f'import sys, {module}; '
            f'bad = sorted(m for m in sys.modules if m.split(".")[0] in {ROS_MODULES!r}); '
            'print(bad); sys.exit(1 if bad else 0)')
    proc = subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, env={**os.environ, 'PYTHONPATH': str(ROOT)})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip() == '[]'


def test_step_and_recorded_topics_with_and_without_the_optional_ones():
    state = topics.CONTROLLER_STATE_TOPICS
    assert topics.step_topics() == topics.STEP_TOPICS
    assert topics.step_topics(imu=True) == topics.STEP_TOPICS + topics.IMU_TOPICS
    assert topics.step_topics(state=True) == topics.STEP_TOPICS + state
    assert topics.step_topics(True, True) == topics.STEP_TOPICS + topics.IMU_TOPICS + state
    assert set(topics.recorded_topics()) == set(topics.STEP_TOPICS) | {topics.DIAGNOSTICS}
    assert set(topics.recorded_topics(imu=True)) == set(topics.TOPICS) - set(state)
    assert set(topics.recorded_topics(state=True)) == (set(topics.TOPICS)
                                                       - set(topics.IMU_TOPICS))
    assert topics.recorded_topics(imu=True, state=True) == tuple(topics.TOPICS)

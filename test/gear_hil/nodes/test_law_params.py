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


"""Tests of gear_hil.nodes.law_params: pid_node runs any law, declared from ROS parameters."""

import math

from gear_control.law import StrutSample
from gear_control.node import PidNode
from gear_control.skyhook import CompensatedSkyhook, CompensatedSkyhookParams
from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
import pytest

DT = 0.001
NO_IMU = {'controller': 'compensated-skyhook', 'law.skyhook_damping_n_s_per_m': 0.0}


def test_a_law_is_declared_with_its_gears_defaults_and_overrides(ros):
    nose = ros.build(PidNode, gear='nose', **NO_IMU)
    left = ros.build(PidNode, gear='left_main', **{**NO_IMU, 'law.damping_fraction': 0.5})
    assert nose.law.name == 'compensated-skyhook'
    assert nose.get_parameter('law.strut_damping_n_s_per_m').value == 1.43e5
    assert left.get_parameter('law.strut_damping_n_s_per_m').value == 6.25e5
    assert left.law.law_params.damping_fraction == 0.5
    assert left.get_parameter('law.valve.gain_n_per_m2').value == 2.0e10
    assert not nose.has_parameter('pid.gains.kp')  # the PID's are not declared
    desc = left.describe_parameter('law.damping_fraction')
    # A live parameter (gear_control.live) is writable; the others are read-only.
    assert not desc.read_only and desc.floating_point_range[0].to_value == 1.0
    assert left.describe_parameter('law.valve.force_sign').read_only


def test_a_law_node_answers_each_sample_as_the_law_offline(ros):
    node = ros.build(PidNode, gear='left_main', dt_s=DT, **NO_IMU)
    peer = ros.peer('strut_peer')
    pub = itf.publisher_factory(peer, False)(itf.strut_topic('left_main'))
    answers = []
    itf.subscription_factory(peer, False)(
        itf.valve_topic('left_main'),
        lambda m: answers.append((itf.from_stamp(m.header.stamp),
                                  itf.valve_value('left_main', m))))
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 1
                          and node.pub_valve.get_subscription_count() >= 1)
    samples = [(0.001 * math.sin(0.3 * k), 0.05 * math.cos(0.3 * k), 100.0 * k)
               for k in range(30)]
    for k, (s, sd, q) in enumerate(samples):
        pub.publish(itf.strut_msg('left_main', itf.step_time_ns(k, DT), s, sd, q))
    assert ros.spin_until(lambda: len(answers) >= len(samples))
    ref = CompensatedSkyhook(CompensatedSkyhookParams(skyhook_damping_n_s_per_m=0.0), DT)
    expected = [(itf.step_time_ns(k, DT), ref.update(StrutSample(itf.step_time_ns(k, DT), *v)))
                for k, v in enumerate(samples)]
    assert answers == expected
    assert any(abs(v) == 0.001 for _, v in expected)  # saturated now and then


@pytest.mark.parametrize('params, needle', [
    ({'controller': 'no-such-law'}, "controller: unknown controller 'no-such-law'"),
    ({'controller': 'lqr'}, "'lqr' is centralised: one node runs it for the three gears"),
    ({**NO_IMU, 'law.damping_fraction': 1.5}, 'law.damping_fraction'),
    ({**NO_IMU, 'pid.gains.kp': 0.5}, 'pid.gains.kp: unknown parameter'),
])
def test_a_bad_law_is_refused_at_start_naming_it(ros, params, needle):
    with pytest.raises(ParameterError, match=needle.replace('(', r'\(')):
        ros.build(PidNode, gear='nose', **params)

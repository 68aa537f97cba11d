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

"""Tests of gear_hil.nodes.central: one node answers the three gears with one law."""

import math
import random

from gear_control.law import StrutSample
from gear_control.laws import load_law
from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.nodes.central import CentralControllerNode
import pytest

DT = 0.001
GEARS = ('nose', 'left_main', 'right_main')


class Plant:
    """Publishes the three gears' strut (and IMU) samples; collects the valve commands."""

    def __init__(self, ros, node, imu=True):
        self.node = ros.peer('central_plant')
        pub = itf.publisher_factory(self.node, False)
        self.strut = [pub(itf.strut_topic(g)) for g in GEARS]
        self.imu = [pub(itf.imu_topic(g)) for g in GEARS] if imu else []
        self.answers = {g: [] for g in GEARS}
        self.states = {g: [] for g in GEARS}
        self.diag = []
        sub = itf.subscription_factory(self.node, False)
        for g in GEARS:
            sub(itf.valve_topic(g), lambda m, g=g: self.answers[g].append(
                (itf.from_stamp(m.header.stamp), itf.valve_value(g, m))))
            sub(itf.controller_state_topic(g), lambda m, g=g: self.states[g].append(
                (itf.from_stamp(m.header.stamp), dict(zip(m.name, m.position)))))
        sub(itf.DIAGNOSTICS, lambda m: self.diag.extend(m.status))
        assert ros.spin_until(lambda: all(p.get_subscription_count() >= 1
                                          for p in self.strut + self.imu)
                              and all(p.get_subscription_count() >= 1
                                      for p in node.pub_valve)
                              and (not imu or min(f.publishers for f in node.imu) >= 1)
                              and all(self.node.count_publishers(itf.controller_state_topic(g))
                                      == 1 for g in GEARS))

    def send(self, k, values, rng):
        t = itf.step_time_ns(k, DT)
        msgs = [(self.strut[i], itf.strut_msg(g, t, *values[i][:3])) for i, g in
                enumerate(GEARS)]
        msgs += [(self.imu[i], itf.imu_msg(g, t, values[i][3])) for i, g in
                 enumerate(GEARS) if self.imu]
        rng.shuffle(msgs)
        for pub, msg in msgs:
            pub.publish(msg)


def _values(k):
    return [(0.001 * math.sin(0.3 * k + i), 0.05 * math.cos(0.2 * k + i), 100.0 * k,
             1.5 * math.sin(0.4 * k - i)) for i in range(3)]


def test_one_node_answers_the_three_gears_as_the_law_offline(ros):
    node = ros.build(CentralControllerNode, controller='compensated-skyhook', dt_s=DT)
    assert node.safe.needs_imu and node.get_parameter('law.nose.damping_fraction').value == 0.8
    plant, rng = Plant(ros, node), random.Random(3)
    for k in range(30):  # lockstep: the next step once the three answers are in
        plant.send(k, _values(k), rng)
        assert ros.spin_until(lambda: all(len(a) == k + 1 for a in plant.answers.values()))
    spec = load_law('compensated-skyhook')
    laws = spec.build(spec.params(), DT)
    g0 = itf.STANDARD_GRAVITY_M_PER_S2
    for i, g in enumerate(GEARS):
        want = [(itf.step_time_ns(k, DT), laws[g].update(StrutSample(
            itf.step_time_ns(k, DT), *_values(k)[i][:3], (_values(k)[i][3] + g0) - g0)))
            for k in range(30)]
        assert [t for t, _ in plant.answers[g]] == [t for t, _ in want]
        assert [v for _, v in plant.answers[g]] == pytest.approx([v for _, v in want],
                                                                 rel=1e-12, abs=1e-18)
    assert node.safe.steps == 30 and node.steps.incomplete == 0
    # Each gear's controller state (contract v1.2): its element of the law's terms.
    from gear_control.skyhook import TERMS
    from gear_control.state import SAFETY_TERMS

    assert ros.spin_until(lambda: all(len(st) == 30 for st in plant.states.values()))
    again = spec.build(spec.params(), DT)
    for i, g in enumerate(GEARS):
        pairs = zip(plant.states[g], plant.answers[g])
        for k, ((t_ns, state), (_, command)) in enumerate(pairs):
            again[g].update(StrutSample(t_ns, *_values(k)[i][:3], (_values(k)[i][3] + g0) - g0))
            assert tuple(state) == TERMS + SAFETY_TERMS and t_ns == itf.step_time_ns(k, DT)
            assert state['command_m'] == command and state['safe_position'] == 0.0
            assert state['force_demand_n'] == pytest.approx(again[g].terms()['force_demand_n'],
                                                            rel=1e-12, abs=1e-9)


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_in_real_time_without_the_imu_every_gear_commands_the_safe_position(ros):
    node = ros.build(CentralControllerNode, controller='skyhook', dt_s=DT, realtime=True,
                     realtime_priority=0)
    plant, rng = Plant(ros, node, imu=False), random.Random(1)
    plant.send(0, _values(0), rng)
    assert ros.spin_until(lambda: all(0 in dict(a) for a in plant.answers.values()))
    assert all({v for _, v in a} == {0.0} for a in plant.answers.values())
    assert ros.spin_until(lambda: len({st.name for st in plant.diag}) == 3)
    assert {(st.name, st.hardware_id) for st in plant.diag} == {
        (f'central_controller_node: {g} safety', g) for g in GEARS}
    assert all(st.level == bytes([itf.ERROR]) for st in plant.diag)


def test_a_law_that_needs_the_imu_refuses_to_run_without_one(ros):
    node = ros.build(CentralControllerNode, controller='skyhook', dt_s=DT,
                     **{'safety.imu_wait_s': 0.3})
    plant = Plant(ros, node, imu=False)
    assert not node.done.done()
    plant.send(0, _values(0), random.Random(2))  # the wait starts with the first samples
    assert ros.spin_until(lambda: node.done.done(), timeout_s=10.0) and node.exit_code == 2


def test_a_bad_law_name_is_refused_at_start(ros):
    with pytest.raises(ParameterError, match="unknown controller 'no-such-law'"):
        ros.build(CentralControllerNode, controller='no-such-law')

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

"""Tests of the kit node: it relays, overrides and withholds commands, and records."""

from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.nodes.conformance import ConformanceNode
from gear_hil.stack.conformance import Collected, kit_valve_topic
import numpy as np
import pytest
from sensor_msgs.msg import JointState

PLAN = {'plan.rate_hz': 100.0, 'plan.gear': 'nose', 'plan.step_m': 0.0004,
        'plan.warmup_s': 0.05, 'plan.step_s': 0.05, 'plan.hold_s': 0.05, 'plan.loss_s': 0.05,
        'plan.recover_s': 0.05, 'plan.duration_s': 0.8,
        'realtime_priority': 0}  # the kit runs in this test's process: no SCHED_FIFO here
PID_M = 0.00012  # what the fake controllers command


def test_the_kit_follows_its_plan_for_one_gear_and_relays_the_others(ros, tmp_path):
    out = tmp_path / 'record.npz'
    kit = ros.build(ConformanceNode, **PLAN, output_path=str(out))
    peer = ros.peer('fake_plant_and_pids')
    pub = itf.publisher_factory(peer, True)
    struts = {g: pub(itf.strut_topic(g)) for g in GEARS}
    pids = {g: peer.create_publisher(JointState, kit_valve_topic(g), itf.REALTIME_QOS)
            for g in GEARS}
    got = {g: [] for g in GEARS}
    subs = [itf.subscription_factory(peer, True)(
        itf.valve_topic(g), lambda m, g=g: got[g].append(
            (itf.from_stamp(m.header.stamp), m.position[0]))) for g in GEARS]
    assert ros.spin_until(lambda: all(s.get_publisher_count() for s in subs)
                          and all(p.get_subscription_count() for p in pids.values())
                          and all(p.get_subscription_count() for p in struts.values()))
    assert ros.spin_until(lambda: kit.rec.ready)  # plant time starts once the loop is closed
    n = 81
    t0 = 3_000_000_000
    for k in range(n):
        t = t0 + k * 10_000_000
        for g in GEARS:
            struts[g].publish(itf.strut_msg(g, t, 0.0, 0.0, 0.0))
        assert ros.spin_until(lambda: len(kit.rec.collected().series[itf.strut_topic('left_main')])
                              > k, 5)
        for g in GEARS:
            pids[g].publish(itf.valve_msg(g, t, PID_M))
        count = {g: len(got[g]) for g in GEARS}
        ros.spin_until(lambda: all(len(got[g]) > count[g] for g in GEARS[1:]), 5)
        ros.spin_until(lambda: len(got['nose']) > count['nose'], 0.05)
    assert kit.done.done() and kit.done.result() is True  # the plan's 0.8 s are over

    sent = dict(got['nose'])
    phase_of = {t0 + k * 10_000_000: kit.plan.phase_at(k * 0.01 + 1e-9) for k in range(n)}
    for stamp, phase in phase_of.items():
        value = sent.get(stamp)
        if phase in ('warmup', 'relay'):
            assert value == PID_M, (phase, stamp)
        elif phase == 'loss':
            assert value is None, stamp   # nothing at all reaches the plant
        else:
            assert value == (-0.0004 if phase == 'minus' else 0.0004), (phase, stamp)
    assert sum(1 for p in phase_of.values() if p == 'loss') == 5
    for g in GEARS[1:]:
        assert [v for _, v in got[g]] == [PID_M] * n
        assert [s for s, _ in got[g]] == sorted(phase_of)

    kit.close()
    with np.load(out) as arrays:
        record = Collected.from_arrays(dict(arrays))
    assert record.t0_ns == t0 and record.plan == kit.plan
    strut = record.series[itf.strut_topic('nose')]
    assert len(strut) == n and strut.values.shape == (n, 3)


def test_plant_time_waits_for_the_loop_to_be_closed(ros):
    kit = ros.build(ConformanceNode, **PLAN, output_path='')
    peer = ros.peer('plant_without_controllers')
    pub = itf.publisher_factory(peer, True)(itf.strut_topic('nose'))
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 1)
    pub.publish(itf.strut_msg('nose', 0, 0.0, 0.0, 0.0))
    assert ros.spin_until(lambda: len(kit.rec.collected().series[itf.strut_topic('nose')]))
    ros.spin_until(lambda: False, 0.6)  # the kit's watch runs: still nobody listens
    assert not kit.rec.ready and kit.rec.t0_ns is None  # recorded, but the plan waits
    kit.close()


def test_malformed_strut_samples_are_counted_not_kept(ros, tmp_path):
    kit = ros.build(ConformanceNode, **PLAN, output_path='')
    peer = ros.peer('bad_plant')
    pub = itf.publisher_factory(peer, True)(itf.strut_topic('nose'))
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 1)
    bad = itf.strut_msg('nose', 0, 0.0, 0.0, 0.0)
    bad.name = ['left_main']
    pub.publish(bad)
    pub.publish(itf.strut_msg('nose', 10_000_000, 0.0, 0.0, 0.0))
    assert ros.spin_until(lambda: len(kit.rec.collected().series[itf.strut_topic('nose')]) == 1)
    assert kit.rec.collected().series[itf.strut_topic('nose')].malformed == 1
    kit.close()  # no output path: nothing written, no error


def test_an_existing_output_file_is_refused_at_startup(ros, tmp_path):
    out = tmp_path / 'record.npz'
    out.write_bytes(b'keep me')
    with pytest.raises(ParameterError, match='record never overwrites') as info:
        ros.build(ConformanceNode, **PLAN, output_path=str(out))
    assert info.value.field == 'output_path' and out.read_bytes() == b'keep me'


def test_close_never_overwrites_a_file_that_appeared_meanwhile(ros, tmp_path):
    out = tmp_path / 'record.npz'
    kit = ros.build(ConformanceNode, **PLAN, output_path=str(out))
    out.write_bytes(b'keep me')
    assert kit.close() is False and out.read_bytes() == b'keep me'
    missing = tmp_path / 'no-dir' / 'record.npz'
    kit = ros.build(ConformanceNode, **PLAN, output_path=str(missing))
    assert kit.close() is False and not missing.exists()  # logged, no traceback
    other = tmp_path / 'other'  # written as named: np.savez(path) would add .npz
    kit = ros.build(ConformanceNode, **PLAN, output_path=str(other))
    assert kit.close() is True
    with np.load(other) as arrays:
        assert Collected.from_arrays(dict(arrays)).plan == kit.plan


def test_a_bad_plan_parameter_is_refused(ros):
    with pytest.raises(ParameterError) as info:
        ros.build(ConformanceNode, **{**PLAN, 'plan.duration_s': 0.2})
    assert info.value.field == 'plan.duration_s'

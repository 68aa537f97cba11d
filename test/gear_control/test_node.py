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

"""Tests of gear_control.node: pid_node answers each strut sample with one valve command."""

import math

from gear_control.law import StrutSample
from gear_control.node import PidNode
from gear_control.params import ControllerParams, MAIN_GAINS, NOSE_GAINS
from gear_control.pid import DiscretePid, PID_TERMS, PidLaw
from gear_control.state import SAFETY_TERMS
from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.contract.topics import SAFE_VALVE_M
import pytest

DT = 0.001


class StrutPeer:
    """Publishes strut samples of one gear; collects the valve commands and controller state."""

    def __init__(self, ros, node):
        gear = self.gear = node.gear
        self.node = ros.peer(f'strut_peer_{gear}')
        self.pub = itf.publisher_factory(self.node, False)(itf.strut_topic(gear))
        self.answers, self.states = [], []
        sub = itf.subscription_factory(self.node, False)
        sub(itf.valve_topic(gear), lambda m: self.answers.append((itf.from_stamp(m.header.stamp),
                                                                 itf.valve_value(gear, m))))
        sub(itf.controller_state_topic(gear), lambda m: self.states.append(
            (itf.from_stamp(m.header.stamp), dict(zip(m.name, m.position)))))
        # Matched both ways (each writer knows its reader): nothing sent from now on is lost.
        assert ros.spin_until(lambda: self.pub.get_subscription_count() >= 1
                              and node.pub_valve.get_subscription_count() >= 1
                              and self.node.count_publishers(
                                  itf.controller_state_topic(gear)) == (node.state is not None))

    def send(self, k, s):
        """Publish s(t_k)."""
        self.pub.publish(itf.strut_msg(self.gear, itf.step_time_ns(k, DT), s, 0.0, 0.0))


def samples(n):
    """Return strut deflections large enough to saturate the valve now and then."""
    return [0.004 * math.sin(0.7 * k) + 0.0005 * k / n for k in range(n)]


def test_each_sample_gets_one_command_equal_to_the_offline_pid(ros):
    node = ros.build(PidNode, gear='left_main', dt_s=DT)
    peer = StrutPeer(ros, node)
    s = samples(30)
    for k, s_k in enumerate(s):
        peer.send(k, s_k)
    assert ros.spin_until(lambda: len(peer.answers) >= len(s))
    ref = DiscretePid(ControllerParams().left_main, DT)
    expected = [(itf.step_time_ns(k, DT), ref.update(s_k)) for k, s_k in enumerate(s)]
    assert peer.answers == expected
    assert any(abs(v) == ControllerParams().left_main.output_limit_m for _, v in expected)
    assert node.answered == len(s) and node.duplicates == 0
    # Its controller state (contract v1.2): the PID's terms with each command, same stamp.
    assert ros.spin_until(lambda: len(peer.states) >= len(s))
    law = PidLaw(ControllerParams().left_main, DT)
    for (t_ns, state), (t_cmd, command), s_k in zip(peer.states, peer.answers, s):
        law.update(StrutSample(t_ns, s_k, 0.0, 0.0))
        assert t_ns == t_cmd and tuple(state) == PID_TERMS + SAFETY_TERMS
        assert state == {**{n: float(v) for n, v in law.terms().items()},
                         'command_m': command, 'safe_position': 0.0}


def test_a_duplicate_stamp_is_not_answered_and_leaves_the_state_alone(ros):
    node = ros.build(PidNode, gear='left_main')
    peer = StrutPeer(ros, node)
    for k in range(3):
        peer.send(k, 0.001 * (k + 1))
    peer.send(2, 0.5)        # same stamp again, another value
    peer.send(1, 0.5)        # an older stamp
    peer.send(3, 0.004)
    assert ros.spin_until(lambda: len(peer.answers) >= 4)
    ref = DiscretePid(ControllerParams().left_main, DT)
    expected = [(itf.step_time_ns(k, DT), ref.update(s)) for k, s in
                enumerate([0.001, 0.002, 0.003, 0.004])]
    assert peer.answers == expected   # in order: the stale samples came before t_3
    assert node.duplicates == 2 and node.answered == 4


def test_passive_answers_neutral(ros):
    node = ros.build(PidNode, gear='right_main', passive=True, publish_state=False)
    assert node.state is None  # no controller state publisher (the peer checks the graph)
    peer = StrutPeer(ros, node)
    for k in range(5):
        peer.send(k, 0.003 * (k + 1))
    assert ros.spin_until(lambda: len(peer.answers) >= 5)
    assert peer.answers == [(itf.step_time_ns(k, DT), 0.0) for k in range(5)]
    assert peer.states == []


def test_gear_defaults_follow_the_gear(ros):
    nose = ros.build(PidNode, gear='nose')
    left = ros.build(PidNode, gear='left_main')
    right = ros.build(PidNode, gear='right_main')
    assert nose.cfg.pid.gains == NOSE_GAINS != MAIN_GAINS
    assert left.cfg.pid.gains == right.cfg.pid.gains == MAIN_GAINS
    assert nose.get_parameter('pid.gains.kp').value == NOSE_GAINS.kp
    assert (nose.gear, left.gear, right.gear) == ('nose', 'left_main', 'right_main')


def test_an_override_changes_only_that_gain(ros):
    node = ros.build(PidNode, gear='nose', **{'pid.gains.kp': 0.25})
    assert node.cfg.pid.gains == NOSE_GAINS.replace(kp=0.25)
    assert node.safe.law.pid.params[0] == node.cfg.pid


def test_invalid_gear_is_a_parameter_error(ros):
    with pytest.raises(ParameterError) as info:
        ros.build(PidNode, gear='tail')
    assert info.value.field == 'gear' and 'tail' in str(info.value)


@pytest.mark.parametrize('name, value', [
    ('pid.gains.kp', 'fast'),
    ('pid.gains.kp', -0.1),
    ('dt_s', 0.5),
    ('pid.output_limit_m', 0.0),
    ('pid.anti_windup', 'back_calculation'),
    ('passive', 1),
])
def test_bad_parameter_is_a_parameter_error_naming_it(ros, name, value):
    with pytest.raises(ParameterError) as info:
        ros.build(PidNode, gear='left_main', **{name: value})
    assert info.value.field == name
    assert str(info.value).startswith(f'{name}: ') and '\n' not in str(info.value)


# ---------------------------------------------------------------- controller safety

class Watch(StrutPeer):
    """A StrutPeer that also collects the node's /diagnostics statuses."""

    def __init__(self, ros, node):
        self.statuses = []
        name = f'{node.get_name()}: safety'  # diagnostic_updater's node: task
        super().__init__(ros, node)
        itf.subscription_factory(self.node, False)(itf.DIAGNOSTICS, lambda m: self.statuses.extend(
            (s.level[0], s.message, {kv.key: kv.value for kv in s.values})
            for s in m.status if s.name == name))
        self.pub_diag = itf.publisher_factory(self.node, False)(itf.DIAGNOSTICS)
        assert ros.spin_until(lambda: node.pub_diag.get_subscription_count() >= 1)

    def send_values(self, k, s, s_dot=0.0):
        """Publish s(t_k) and s_dot(t_k)."""
        self.pub.publish(itf.strut_msg(self.gear, itf.step_time_ns(k, DT), s, s_dot, 0.0))

    def levels(self):
        """Return the (level, message head) of every status seen."""
        return [(level, msg.split(':')[0]) for level, msg, _ in self.statuses]


def test_a_nan_sample_is_answered_safe_reported_and_control_resumes(ros):
    node = ros.build(PidNode, gear='nose')
    peer = Watch(ros, node)
    s = [0.001] * 5 + [math.nan] + [0.001] * 5
    for k, s_k in enumerate(s):
        peer.send(k, s_k)
    assert ros.spin_until(lambda: len(peer.answers) >= 11 and len(peer.statuses) >= 2)
    assert [t for t, _ in peer.answers] == [itf.step_time_ns(k, DT) for k in range(11)]
    ref = DiscretePid(ControllerParams().nose, DT)
    before = [ref.update(x) for x in s[:5]]
    fresh = DiscretePid(ControllerParams().nose, DT)
    after = [fresh.update(x) for x in s[8:]]
    assert [v for _, v in peer.answers] == before + [SAFE_VALVE_M] * 3 + after
    assert ros.spin_until(lambda: len(peer.states) >= 11)
    assert [st['safe_position'] for _, st in peer.states] == [0.0] * 5 + [1.0] * 3 + [0.0] * 3
    assert all(math.isnan(st['error_m']) for _, st in peer.states[5:8])  # the law did not run
    assert [st['command_m'] for _, st in peer.states] == [v for _, v in peer.answers]
    assert peer.levels() == [(itf.ERROR, 'bad_sample'), (itf.OK, 'running')]
    assert peer.statuses[0][2]['bad_samples'] == '1'
    assert peer.statuses[1][2]['resumed'] == '1' and peer.statuses[1][2]['fault'] == 'none'


@pytest.mark.parametrize('s, s_dot', [(0.6, 0.0), (0.0, -12.0), (None, 0.0)])
def test_an_out_of_range_or_malformed_sample_is_answered_safe(ros, s, s_dot):
    node = ros.build(PidNode, gear='left_main')
    peer = Watch(ros, node)
    peer.send(0, 0.0005)
    if s is None:  # another gear's joint: not a sample of this gear
        peer.pub.publish(itf.strut_msg('nose', itf.step_time_ns(1, DT), 0.0, 0.0, 0.0))
    else:
        peer.send_values(1, s, s_dot)
    assert ros.spin_until(lambda: len(peer.answers) >= 2 and peer.statuses)
    assert peer.answers[1] == (itf.step_time_ns(1, DT), SAFE_VALVE_M)
    assert peer.levels() == [(itf.ERROR, 'bad_sample')]
    assert node.safe.law.pid.integrator_m == 0.0 and node.safe.faulted


def test_bytes_that_are_no_joint_state_are_dropped_and_the_next_sample_answered(ros):
    node = ros.build(PidNode, gear='left_main')
    peer = Watch(ros, node)
    peer.pub.publish(b'\x00\x01\x00\x00 not a JointState')  # raw bytes, no stamp to answer
    peer.send(0, 0.0005)
    assert ros.spin_until(lambda: len(peer.answers) >= 1)
    assert peer.answers == [(0, DiscretePid(ControllerParams().left_main, DT).update(0.0005))]
    assert node._unreadable == 1 and not node.safe.faulted


def test_a_sample_with_a_frame_id_is_read_by_the_general_decoder(ros):
    node = ros.build(PidNode, gear='left_main')
    peer = Watch(ros, node)
    msg = itf.strut_msg('left_main', 0, 0.0005, 0.0, 0.0)
    msg.header.frame_id = 'left_main_strut'  # another CDR layout, still the contract
    peer.pub.publish(msg)
    assert ros.spin_until(lambda: len(peer.answers) >= 1)
    assert peer.answers == [(0, DiscretePid(ControllerParams().left_main, DT).update(0.0005))]


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_stale_data_in_real_time_gives_newer_safe_commands_then_resumes(ros):
    node = ros.build(PidNode, gear='left_main', realtime=True, realtime_priority=0,
                     **{'safety.strut_timeout_s': 0.05})
    assert node.stale_timer is not None
    assert node.stale_timer.timer_period_ns == 25_000_000   # half the timeout
    peer = Watch(ros, node)
    for k in range(5):
        peer.send(k, 0.0005)
    assert ros.spin_until(lambda: len(peer.answers) >= 5)
    assert ros.spin_until(lambda: len(peer.answers) >= 9 and peer.statuses)
    stale = peer.answers[5:]
    assert all(v == SAFE_VALVE_M for _, v in stale)
    stamps = [t for t, _ in stale]
    assert stamps == sorted(set(stamps)) and stamps[0] > itf.step_time_ns(4, DT) + 49_000_000
    assert peer.levels()[0] == (itf.ERROR, 'stale')
    assert node.safe.counters['stale'] == 1 and node.safe.law.pid.integrator_m == 0.0
    # Good data again: three samples (resume_after_samples), then the fresh PID.
    n = len(peer.answers)
    for k in range(5, 9):
        peer.send(k, 0.0005)
    assert ros.spin_until(lambda: (itf.step_time_ns(8, DT), ) in {a[:1] for a in peer.answers}
                          and peer.levels()[-1] == (itf.OK, 'running'))
    answers = dict(peer.answers[n:])
    fresh = DiscretePid(ControllerParams().left_main, DT)
    assert [answers[itf.step_time_ns(k, DT)] for k in range(5, 9)] == [
        SAFE_VALVE_M, SAFE_VALVE_M, fresh.update(0.0005), fresh.update(0.0005)]
    assert peer.statuses[-1][2]['resumed'] == '1'


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_the_plants_last_status_disarms_the_stale_check(ros):
    node = ros.build(PidNode, gear='nose', realtime=True, realtime_priority=0,
                     **{'safety.strut_timeout_s': 0.05})
    peer = Watch(ros, node)
    assert ros.spin_until(lambda: peer.pub_diag.get_subscription_count() >= 2)
    for k in range(3):
        peer.send(k, 0.0)
    peer.pub_diag.publish(itf.diagnostics_msg(itf.step_time_ns(3, DT), 'plant_node: step loop',
                                              itf.OK,
                                              'running', {'step': 3, 'steps_total': 3}))
    assert ros.spin_until(lambda: len(peer.answers) >= 3)
    assert not ros.spin_until(lambda: len(peer.answers) > 3 or peer.statuses, timeout_s=0.4)
    assert node.safe.counters['stale'] == 0


def test_a_backward_clock_jump_is_followed_not_ignored(ros):
    node = ros.build(PidNode, gear='left_main')
    peer = Watch(ros, node)
    ks = list(range(100, 105)) + list(range(0, 8))     # a restarted plant starts again at 0
    for k in ks:
        peer.send(k, 0.0005)
    assert ros.spin_until(lambda: len(peer.answers) >= len(ks) and len(peer.statuses) >= 2)
    assert [t for t, _ in peer.answers] == [itf.step_time_ns(k, DT) for k in ks]
    fresh = DiscretePid(ControllerParams().left_main, DT)
    assert [v for _, v in peer.answers[5:]] == [SAFE_VALVE_M] * 3 + [
        fresh.update(0.0005) for _ in range(5)]
    assert peer.levels() == [(itf.ERROR, 'clock_jump'), (itf.OK, 'running')]
    assert node.duplicates == 0 and node.safe.counters['clock_jumps'] == 1


def test_a_forward_clock_jump_resets_and_answers_safe(ros):
    node = ros.build(PidNode, gear='left_main')
    peer = Watch(ros, node)
    for k in (0, 1, 2, 50):
        peer.send(k, 0.0005)
    assert ros.spin_until(lambda: len(peer.answers) >= 4 and peer.statuses)
    assert peer.answers[3] == (itf.step_time_ns(50, DT), SAFE_VALVE_M)
    assert peer.levels() == [(itf.ERROR, 'clock_jump')]


def test_lockstep_has_no_stale_check(ros):
    node = ros.build(PidNode, gear='nose', **{'safety.strut_timeout_s': 0.002})
    assert node.stale_timer is None
    peer = Watch(ros, node)
    for k in range(3):
        peer.send(k, 0.0)
    assert ros.spin_until(lambda: len(peer.answers) >= 3)
    assert not ros.spin_until(lambda: len(peer.answers) > 3 or peer.statuses, timeout_s=0.4)
    assert node.safe.counters['stale'] == 0 and not node.safe.faulted


def test_a_timeout_not_above_one_period_is_a_parameter_error(ros):
    with pytest.raises(ParameterError) as info:
        ros.build(PidNode, gear='nose', dt_s=0.002, **{'safety.strut_timeout_s': 0.001})
    assert info.value.field == 'safety.strut_timeout_s'


# -- a law that needs the airframe IMU (contract v1.1) ----------------------------------------

class ImuPeer(StrutPeer):
    """A plant that publishes strut and IMU samples of one gear, in the order asked."""

    def __init__(self, ros, node, imu=True):
        super().__init__(ros, node)
        self.diag = []
        itf.subscription_factory(self.node, False)(
            itf.DIAGNOSTICS, lambda m: self.diag.extend(m.status))
        self.imu = itf.publisher_factory(self.node, False)(itf.imu_topic(self.gear)) \
            if imu else None
        if imu:
            assert ros.spin_until(lambda: self.imu.get_subscription_count() >= 1
                                  and node.imu.publishers >= 1)

    def send_pair(self, k, s, sd, q, a, imu_first):
        t = itf.step_time_ns(k, DT)
        strut = itf.strut_msg(self.gear, t, s, sd, q)
        imu = itf.imu_msg(self.gear, t, a)
        for pub, msg in ((self.imu, imu), (self.pub, strut))[::1 if imu_first else -1]:
            pub.publish(msg)


def _imu_samples(n):
    return [(0.001 * math.sin(0.3 * k), 0.05 * math.cos(0.3 * k), 100.0 * k,
             2.0 * math.sin(0.45 * k)) for k in range(n)]


def test_an_imu_law_answers_each_strut_sample_with_the_imu_sample_of_its_stamp(ros):
    from gear_control.law import StrutSample
    from gear_control.skyhook import CompensatedSkyhook

    node = ros.build(PidNode, gear='right_main', dt_s=DT, controller='compensated-skyhook')
    assert node.safe.needs_imu and node.imu is not None
    peer = ImuPeer(ros, node)
    data = _imu_samples(40)
    for k, (s, sd, q, a) in enumerate(data):  # lockstep: the next pair once this one answered
        peer.send_pair(k, s, sd, q, a, imu_first=k % 3 == 0)
        assert ros.spin_until(lambda: len(peer.answers) == k + 1)
    ref = CompensatedSkyhook(CompensatedSkyhook.default_params('right_main'), DT)
    want = [(itf.step_time_ns(k, DT), ref.update(StrutSample(
        itf.step_time_ns(k, DT), s, sd, q, (a + itf.STANDARD_GRAVITY_M_PER_S2)
        - itf.STANDARD_GRAVITY_M_PER_S2))) for k, (s, sd, q, a) in enumerate(data)]
    assert peer.answers == want
    assert len({v for _, v in want}) > 10 and node.imu.pairing.lost == 0


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_in_real_time_an_imu_law_without_an_imu_publisher_commands_the_safe_position(ros):
    node = ros.build(PidNode, gear='nose', dt_s=DT, controller='skyhook', realtime=True,
                     realtime_priority=0)
    peer = ImuPeer(ros, node, imu=False)
    for k in range(3):
        peer.send(k, 0.001)
        assert ros.spin_until(lambda: itf.step_time_ns(k, DT) in dict(peer.answers))
    # Each sample answered at once with the safe position (stale checks may add more).
    assert {v for _, v in peer.answers} == {SAFE_VALVE_M}
    assert ros.spin_until(lambda: any(st.level == bytes([itf.ERROR]) for st in peer.diag))
    err = next(st for st in peer.diag if st.level == bytes([itf.ERROR]))
    assert 'no IMU sample of this stamp' in err.message
    assert node.safe.counters['bad_samples'] == 3


@pytest.mark.realtime  # timing matters: make test runs it alone
@pytest.mark.parametrize('realtime', [True, False])
def test_an_imu_law_refuses_to_run_once_the_struts_come_without_an_imu(ros, realtime):
    # The strut topic has a publisher and the IMU topic none for safety.imu_wait_s: the
    # node ends its spin (node.done) with exit code 2, in either mode.
    node = ros.build(PidNode, gear='nose', dt_s=DT, controller='skyhook', realtime=realtime,
                     realtime_priority=0, **{'safety.imu_wait_s': 0.3})
    peer = ImuPeer(ros, node, imu=False)
    assert not node.done.done() and node.exit_code == 0
    peer.send(0, 0.001)  # the wait starts with the first strut sample (ImuFeed.refusal)
    assert ros.spin_until(lambda: node.done.done(), timeout_s=10.0)
    assert node.exit_code == 2


def test_an_unreadable_imu_message_is_counted_with_the_unreadable_samples(ros):
    node = ros.build(PidNode, gear='nose', dt_s=DT, controller='skyhook')
    peer = ImuPeer(ros, node)
    peer.imu.publish(b'\x00\x01\x00\x00 not an Imu')
    assert ros.spin_until(lambda: node.imu.unreadable == 1)
    assert node._values() == {'unreadable_samples': 1}


def test_a_law_without_the_imu_has_no_such_check(ros):
    node = ros.build(PidNode, gear='nose', dt_s=DT)
    assert node.imu is None and not hasattr(node, 'done')


def test_in_lockstep_an_imu_law_waits_for_the_imu_sample_even_before_its_publisher_matches(ros):
    node = ros.build(PidNode, gear='nose', dt_s=DT, controller='skyhook')
    peer = ImuPeer(ros, node, imu=False)
    peer.send(0, 0.001)
    ros.spin_until(lambda: node.imu.pairing._waiting is not None)
    assert node.imu.pairing._waiting is not None and peer.answers == []  # it waits
    imu = itf.publisher_factory(peer.node, False)(itf.imu_topic('nose'))
    assert ros.spin_until(lambda: imu.get_subscription_count() >= 1)
    imu.publish(itf.imu_msg('nose', 0, 0.5))
    assert ros.spin_until(lambda: len(peer.answers) == 1)
    assert peer.answers[0][0] == 0 and node.safe.counters['bad_samples'] == 0

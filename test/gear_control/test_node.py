"""Tests of gear_control.node: pid_node answers each strut sample with one valve command."""

import math

import pytest

from gear_control.node import PidNode
from gear_control.params import MAIN_GAINS, NOSE_GAINS, ControllerParams
from gear_control.pid import DiscretePid
from gear_hil import interfaces as itf
from gear_hil.errors import ParameterError

DT = 0.001
DEADLINE_S = 10.0


class StrutPeer:
    """Publishes strut samples of one gear and collects the valve commands."""

    def __init__(self, ros, node):
        gear = self.gear = node.gear
        self.node = ros.peer(f'strut_peer_{gear}')
        self.pub = itf.publisher_factory(self.node, False)(itf.strut_topic(gear))
        self.answers = []
        itf.subscription_factory(self.node, False)(
            itf.valve_topic(gear),
            lambda m: self.answers.append((itf.from_stamp(m.header.stamp),
                                           itf.valve_value(gear, m))))
        # Matched both ways (each writer knows its reader): nothing sent from now on is lost.
        assert ros.spin_until(lambda: self.pub.get_subscription_count() >= 1
                              and node.pub_valve.get_subscription_count() >= 1)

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
    node = ros.build(PidNode, gear='right_main', passive=True)
    peer = StrutPeer(ros, node)
    for k in range(5):
        peer.send(k, 0.003 * (k + 1))
    assert ros.spin_until(lambda: len(peer.answers) >= 5)
    assert peer.answers == [(itf.step_time_ns(k, DT), 0.0) for k in range(5)]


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
    assert node.pid.params[0] == node.cfg.pid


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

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

"""Tests of gear_hil.nodes.lockstep.StepGate: which inputs of a step have arrived."""

import itertools

from gear_hil.contract.topics import ERROR, SAFE_VALVE_M
from gear_hil.nodes.lockstep import (controller_loss_message, PlantInputs, runway_loss_message,
                                     StepGate)
import numpy as np
import pytest

ELEV = np.array([0.01, 0.02, 0.03])
RATE = np.array([-0.1, -0.2, -0.3])


def _runway(k):
    """Distinct runway values of step k."""
    return ELEV + k, RATE - k


def _command(i, k):
    """Distinct valve command of gear i at step k."""
    return 1e-4 * (k + 1) + 1e-6 * i


def _fill(gate, k):
    gate.add_runway(k, *_runway(k))
    for i in range(3):
        gate.add_command(i, k, _command(i, k))


def test_new_gate_waits_for_everything_of_step_0():
    gate = StepGate()
    assert gate.n_gears == 3
    assert gate.next_step == 0
    assert (gate.duplicates, gate.stale) == (0, 0)
    assert not gate.ready()
    assert gate.missing() == ['runway', 'command 0', 'command 1', 'command 2']


EVENTS = [('runway',), ('cmd', 0), ('cmd', 1), ('cmd', 2)]


@pytest.mark.parametrize('order', list(itertools.permutations(EVENTS)))
def test_ready_only_when_runway_and_all_commands_are_here_in_any_order(order):
    gate = StepGate()
    for n, event in enumerate(order):
        assert not gate.ready(), f'ready after only {order[:n]}'
        if event[0] == 'runway':
            gate.add_runway(0, *_runway(0))
        else:
            gate.add_command(event[1], 0, _command(event[1], 0))
        expected = [('runway' if e[0] == 'runway' else f'command {e[1]}')
                    for e in EVENTS if e not in order[:n + 1]]
        assert gate.missing() == expected
    assert gate.ready()
    assert gate.missing() == []
    elevation, rate, cmds = gate.take()
    assert np.array_equal(elevation, ELEV) and np.array_equal(rate, RATE)
    assert cmds.tolist() == [_command(i, 0) for i in range(3)]
    assert (gate.duplicates, gate.stale) == (0, 0)


def test_missing_names_only_what_is_absent():
    gate = StepGate()
    gate.add_command(1, 0, 0.0)
    assert gate.missing() == ['runway', 'command 0', 'command 2']
    gate.add_runway(0, ELEV, RATE)
    assert gate.missing() == ['command 0', 'command 2']


def test_inputs_of_other_steps_do_not_make_next_step_ready():
    gate = StepGate()
    gate.add_runway(0, *_runway(0))
    gate.add_command(0, 0, 0.1)
    gate.add_command(1, 0, 0.2)
    gate.add_command(2, 1, 0.3)  # gear 2's command for step 1, not step 0
    assert not gate.ready()
    assert gate.missing() == ['command 2']


def test_messages_ahead_of_time_are_buffered():
    gate = StepGate()
    for k in (3, 1, 2):  # future steps, out of order
        _fill(gate, k)
    assert not gate.ready()
    assert gate.missing() == ['runway', 'command 0', 'command 1', 'command 2']
    _fill(gate, 0)
    for k in range(4):
        assert gate.ready()
        elevation, rate, cmds = gate.take()
        e, r = _runway(k)
        assert np.array_equal(elevation, e) and np.array_equal(rate, r)
        assert cmds.tolist() == [_command(i, k) for i in range(3)]
        assert gate.next_step == k + 1
    assert not gate.ready()
    assert (gate.duplicates, gate.stale) == (0, 0)


def test_take_returns_arrays_of_float_in_gear_order():
    gate = StepGate()
    gate.add_command(2, 0, 3)  # ints become floats
    gate.add_command(0, 0, 1)
    gate.add_command(1, 0, 2)
    gate.add_runway(0, [1, 2, 3], (4, 5, 6))
    elevation, rate, cmds = gate.take()
    for a in (elevation, rate, cmds):
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (3,)
    assert elevation.tolist() == [1.0, 2.0, 3.0]
    assert rate.tolist() == [4.0, 5.0, 6.0]
    assert cmds.tolist() == [1.0, 2.0, 3.0]


def test_take_moves_to_the_next_step_and_forgets_the_taken_one():
    gate = StepGate()
    _fill(gate, 0)
    gate.take()
    assert gate.next_step == 1
    assert not gate.ready()
    assert gate.missing() == ['runway', 'command 0', 'command 1', 'command 2']
    with pytest.raises(RuntimeError):
        gate.take()


def test_duplicates_are_counted_and_the_first_value_kept():
    gate = StepGate()
    gate.add_runway(0, ELEV, RATE)
    gate.add_runway(0, ELEV * 100, RATE * 100)
    gate.add_command(1, 0, 0.5)
    gate.add_command(1, 0, 9.0)
    gate.add_command(1, 0, 9.0)
    assert gate.duplicates == 3
    assert gate.stale == 0
    assert not gate.ready()  # a duplicate does not stand in for another gear
    assert gate.missing() == ['command 0', 'command 2']
    gate.add_command(0, 0, 0.25)
    gate.add_command(2, 0, 0.75)
    elevation, rate, cmds = gate.take()
    assert np.array_equal(elevation, ELEV) and np.array_equal(rate, RATE)
    assert cmds.tolist() == [0.25, 0.5, 0.75]
    assert gate.duplicates == 3


def test_duplicates_of_buffered_future_steps_are_counted():
    gate = StepGate()
    gate.add_runway(5, ELEV, RATE)
    gate.add_runway(5, ELEV, RATE)
    gate.add_command(0, 5, 0.1)
    gate.add_command(0, 5, 0.2)
    assert gate.duplicates == 2


def test_stale_messages_are_counted_and_ignored():
    gate = StepGate()
    for k in range(2):
        _fill(gate, k)
        gate.take()
    assert gate.next_step == 2
    gate.add_runway(1, ELEV, RATE)
    gate.add_runway(0, ELEV, RATE)
    gate.add_command(0, 1, 0.1)
    gate.add_command(2, 0, 0.1)
    assert gate.stale == 4
    assert gate.duplicates == 0
    assert not gate.ready()
    assert gate.missing() == ['runway', 'command 0', 'command 1', 'command 2']
    _fill(gate, 2)
    assert gate.ready()
    assert gate.take()[2].tolist() == [_command(i, 2) for i in range(3)]
    assert gate.stale == 4


def test_take_when_not_ready_raises_with_the_missing_list():
    gate = StepGate()
    gate.add_command(1, 0, 0.0)
    with pytest.raises(RuntimeError,
                       match='step 0 is not ready: waits for runway, command 0, command 2'):
        gate.take()
    assert gate.next_step == 0  # nothing consumed
    gate.add_runway(0, ELEV, RATE)
    gate.add_command(0, 0, 0.0)
    with pytest.raises(RuntimeError, match='step 0 is not ready: waits for command 2$'):
        gate.take()
    gate.add_command(2, 0, 0.0)
    gate.take()
    with pytest.raises(RuntimeError, match='step 1 is not ready: waits for runway, '
                                           'command 0, command 1, command 2'):
        gate.take()


@pytest.mark.parametrize('n_gears', [1, 2, 5])
def test_other_gear_counts(n_gears):
    gate = StepGate(n_gears)
    gate.add_runway(0, ELEV, RATE)
    for i in range(n_gears):
        assert not gate.ready()
        gate.add_command(i, 0, float(i))
    assert gate.ready()
    assert gate.take()[2].tolist() == [float(i) for i in range(n_gears)]


def test_pop_runway_returns_the_sample_and_drops_older_ones():
    gate = StepGate()
    for k in (0, 1, 2, 4, 5):
        gate.add_runway(k, *_runway(k))
    elevation, rate = gate.pop_runway(2)
    e, r = _runway(2)
    assert np.array_equal(elevation, e) and np.array_equal(rate, r)
    assert gate.next_step == 3
    assert gate.pop_runway(0) is None   # dropped when step 2 was popped
    assert gate.pop_runway(1) is None
    assert gate.next_step == 2
    assert gate.pop_runway(3) is None   # never arrived
    assert gate.next_step == 4
    elevation, _ = gate.pop_runway(5)   # drops 4 unread
    assert np.array_equal(elevation, _runway(5)[0])
    assert gate.pop_runway(4) is None
    assert gate.stale == 0


def test_pop_runway_makes_older_arrivals_stale():
    gate = StepGate()
    gate.add_runway(7, ELEV, RATE)
    assert gate.pop_runway(7) is not None
    gate.add_runway(6, ELEV, RATE)
    gate.add_runway(7, ELEV, RATE)
    assert gate.stale == 2
    gate.add_runway(8, ELEV + 1, RATE)
    assert np.array_equal(gate.pop_runway(8)[0], ELEV + 1)
    assert gate.pop_runway(8) is None  # popped once only


def test_gate_can_start_at_a_later_step():
    gate = StepGate(3, start_step=40)
    assert gate.next_step == 40
    gate.add_command(0, 39, 0.0)
    assert gate.stale == 1
    _fill(gate, 40)
    assert gate.take()[2].tolist() == [_command(i, 40) for i in range(3)]
    assert gate.next_step == 41


def test_a_passive_gear_is_not_waited_for_and_gets_the_safe_position():
    gate = StepGate()
    gate.add_runway(0, *_runway(0))
    gate.add_command(0, 0, 0.1)
    gate.add_command(2, 0, 0.3)
    assert not gate.ready() and gate.missing_commands() == [1]
    assert gate.overdue(1.0, 2.0) == [] and gate.overdue(2.5, 2.0) == [1]
    gate.set_passive(1)
    assert gate.ready() and gate.missing() == [] and gate.missing_commands() == []
    assert gate.absent() == [1]
    assert gate.take()[2].tolist() == [0.1, SAFE_VALVE_M, 0.3]
    # Still passive at the next step; its command, when it comes, takes it back.
    gate.add_runway(1, *_runway(1))
    gate.add_command(0, 1, 0.1)
    gate.add_command(2, 1, 0.3)
    assert gate.ready()
    assert gate.add_command(1, 1, 0.2) is True
    assert gate.passive == {} and gate.resumed == 1 and gate.absent() == []
    assert gate.take()[2].tolist() == [0.1, 0.2, 0.3]
    gate.add_runway(2, *_runway(2))
    gate.add_command(0, 2, 0.1)
    gate.add_command(2, 2, 0.3)
    assert not gate.ready() and gate.missing() == ['command 1']  # waited for again


def test_only_a_command_from_before_the_loss_leaves_a_passive_gear_passive():
    gate = StepGate()
    for k in range(2):
        _fill(gate, k)
        gate.take()
    gate.set_passive(2)                      # at step 2
    assert gate.add_command(2, 1, 0.5) is False
    assert gate.passive == {2: 2} and gate.stale == 1
    gate.add_runway(2, *_runway(2))
    gate.add_command(0, 2, 0.1)
    gate.add_command(1, 2, 0.1)
    gate.take()                              # step 2 without gear 2
    assert gate.add_command(2, 2, 0.5) is True   # late, unused, but the controller lives
    assert gate.passive == {} and gate.stale == 2 and gate.resumed == 1
    assert gate.missing_commands() == [0, 1, 2]


def test_controller_loss_message_names_gears_step_and_time():
    assert controller_loss_message(['nose'], 1234, 0.001, 2.0) == (
        'no valve command from pid for gear nose at step 1234 (t = 1.234 s) within 2 s')
    assert 'gears nose, right_main at step 5' in controller_loss_message(
        ['nose', 'right_main'], 5, 0.001, 0.5)


def _inputs(realtime, start_step=0):
    return PlantInputs(3, 0.001, 0.003, 1e-3, realtime, start_step)


def test_plant_inputs_lockstep_takes_a_step_once_complete_with_non_finite_made_safe():
    inp = _inputs(False)
    assert inp.take() is None
    inp.add_runway(0, *_runway(0))
    for i, v in enumerate([1e-4, float('nan'), 3e-4]):
        assert inp.add_command(i, 0, v) is False
    step = inp.take()
    assert step.step == 0 and np.array_equal(step.elevation_m, _runway(0)[0])
    assert step.commands.commands_m.tolist() == [1e-4, 0.0, 3e-4]
    assert step.commands.causes == (None, 'non_finite', None)
    assert inp.take() is None


def test_plant_inputs_controller_loss_fails_or_makes_the_gear_passive():
    gears = ('nose', 'left_main', 'right_main')
    for passive in (False, True):
        inp = _inputs(False, start_step=7)
        inp.add_runway(7, *_runway(7))
        inp.add_command(0, 7, 1e-4)
        inp.add_command(2, 7, 1e-4)
        assert inp.controller_loss(1.0, 2.0, passive, gears, 0.001) is None
        loss = inp.controller_loss(2.1, 2.0, passive, gears, 0.001)
        assert loss.level == ERROR and loss.values == {'step': 7, 'lost': 'left_main'}
        assert loss.message == ('no valve command from pid for gear left_main at step 7 '
                                '(t = 0.007 s) within 2 s')
        assert loss.log.startswith(loss.message)
        step = inp.take()
        if not passive:
            assert step is None and inp.gate.passive == {}
            continue
        assert 'passive' in loss.log
        assert step.commands.commands_m.tolist() == [1e-4, 0.0, 1e-4]
        assert step.commands.causes == (None, 'lost', None)
        assert step.commands.transitions[0].cause == 'lost'
        assert inp.status(gears, {}, {}).values['lost_left_main'] == 1


def test_plant_inputs_real_time_takes_whatever_arrived_holding_the_runway():
    inp = _inputs(True, start_step=100)
    step = inp.take_at(100)
    assert step.runway_held and step.commands.causes == ('missing',) * 3
    assert step.elevation_m.tolist() == [0.0] * 3
    inp.add_runway(101, *_runway(101))
    for i in range(3):
        inp.add_command(i, 101, 2e-4)
    step = inp.take_at(101)
    assert not step.runway_held and step.command_age_steps == 0
    assert step.commands.commands_m.tolist() == [2e-4] * 3
    step = inp.take_at(105)                        # no new sample or command: 4 steps old
    assert step.runway_held and np.array_equal(step.elevation_m, _runway(101)[0])
    assert step.command_age_steps == 4 and step.commands.causes == ('stale',) * 3
    assert inp.take() is None                      # lockstep take: not in real time
    assert inp.controller_loss(10.0, 1.0, True, 'abc', 0.001) is None
    st = inp.status(('a', 'b', 'c'), {'step': 105}, {})
    assert st.level == ERROR and st.values['stale_a'] == 1 and st.values['missing_a'] == 1


def test_runway_loss_message_names_the_runway_and_step():
    assert runway_loss_message(1234, 0.001, 2.0) == (
        'no runway sample from runway_node at step 1234 (t = 1.234 s) within 2 s')


@pytest.mark.parametrize('passive', [False, True])
def test_plant_inputs_watchdog_a_missing_runway_sample_ends_the_run(passive):
    gears = ('nose', 'left_main', 'right_main')
    inp = _inputs(False, start_step=7)
    for i in range(3):
        inp.add_command(i, 7, 1e-4)
    assert not inp.gate.has_runway()
    assert inp.watchdog(2.0, 2.0, passive, gears, 0.001) is None
    report, end = inp.watchdog(2.1, 2.0, passive, gears, 0.001)
    assert end is True                      # no passive option: no safe excitation
    assert report.level == ERROR and report.values == {'step': 7, 'lost': 'runway'}
    assert report.message == report.log == runway_loss_message(7, 0.001, 2.0)
    inp.add_runway(7, *_runway(7))
    assert inp.gate.has_runway() and inp.watchdog(2.1, 2.0, passive, gears, 0.001) is None
    assert inp.take().step == 7


def test_plant_inputs_watchdog_reports_the_runway_alone_when_commands_miss_too():
    gears = ('nose', 'left_main', 'right_main')
    inp = _inputs(False)
    inp.add_command(0, 0, 1e-4)
    report, end = inp.watchdog(5.0, 2.0, True, gears, 0.001)
    assert end and report.values['lost'] == 'runway' and inp.gate.passive == {}


def test_plant_inputs_watchdog_controller_loss_ends_the_run_unless_passive():
    gears = ('nose', 'left_main', 'right_main')
    for passive in (False, True):
        inp = _inputs(False)
        inp.add_runway(0, *_runway(0))
        inp.add_command(0, 0, 1e-4)
        report, end = inp.watchdog(2.1, 2.0, passive, gears, 0.001)
        assert end is not passive and report.values == {'step': 0,
                                                        'lost': 'left_main right_main'}


def test_plant_inputs_watchdog_is_off_in_real_time():
    assert _inputs(True).watchdog(10.0, 1.0, False, 'abc', 0.001) is None
    assert _inputs(True).runway_loss(10.0, 1.0, 0.001) is None


def test_plant_inputs_counts_malformed_messages_in_the_status():
    inp = _inputs(False)
    assert 'malformed' not in inp.status('abc', {}, {}).values
    assert inp.add_malformed() is True and inp.add_malformed() is False
    assert inp.malformed == 2 and inp.status('abc', {}, {}).values['malformed'] == 2

"""Tests of gear_hil.lockstep.StepGate: which inputs of a step have arrived."""

import itertools

import numpy as np
import pytest

from gear_hil.lockstep import StepGate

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

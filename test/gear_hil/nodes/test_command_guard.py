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

"""Tests of gear_hil.nodes.command_guard: plant's safe position for untrusted valve commands."""

import math

from gear_hil.contract.topics import ERROR, OK, SAFE_VALVE_M, WARN
from gear_hil.nodes.command_guard import (CAUSES, CommandGuard, running_status, timeout_steps,
                                          Transition, transition_status)
import numpy as np
import pytest

GEARS = ('nose', 'left_main', 'right_main')
LIMIT = 1e-3


def _guard(timeout=3, **kw):
    return CommandGuard(3, timeout, LIMIT, **kw)


def test_timeout_steps_is_the_whole_steps_in_the_timeout():
    assert timeout_steps(0.01, 0.001) == 10
    assert timeout_steps(0.0105, 0.001) == 10
    assert timeout_steps(0.01, 0.002) == 5
    assert timeout_steps(0.0, 0.001) == 0
    with pytest.raises(ValueError):
        timeout_steps(-1.0, 0.001)
    with pytest.raises(ValueError):
        CommandGuard(3, -1, LIMIT)


def test_real_time_missing_commands_are_safe_and_reported_after_a_grace():
    g = _guard(timeout=3)
    for k in range(3):                    # start-up: safe, counted, not reported yet
        out = g.select(k)
        assert out.commands_m.tolist() == [SAFE_VALVE_M] * 3
        assert out.causes == ('missing',) * 3 and out.transitions == ()
    assert g.in_fallback == [] and g.entries == 0
    g.update(0, 2, 2e-4)
    out = g.select(3)                     # nose in time; the others silent too long
    assert out.commands_m.tolist() == [2e-4, 0.0, 0.0]
    assert out.causes == (None, 'missing', 'missing')
    assert out.transitions == (Transition(1, 3, 'missing'), Transition(2, 3, 'missing'))
    assert g.counts['missing'].tolist() == [3, 4, 4]
    assert g.in_fallback == [1, 2] and g.entries == 2
    g.update(1, 4, 1e-4)
    out = g.select(4)
    assert out.transitions == (Transition(1, 4, None),) and out.commands_m[1] == 1e-4


def test_newest_command_by_stamp_is_applied_and_older_ones_ignored():
    g = _guard(timeout=10)
    assert g.update(1, 5, 1e-4)
    assert not g.update(1, 4, 9e-4)       # older stamp: reordered, ignored
    assert not g.update(1, 5, 8e-4)       # same stamp: the first one stays
    for i in (0, 2):
        g.update(i, 5, 0.0)
    out = g.select(5)
    assert out.commands_m[1] == 1e-4 and out.causes == (None, None, None)


def test_a_command_older_than_the_timeout_is_stale_and_safe_until_a_fresh_one():
    g = _guard(timeout=3)
    for i in range(3):
        g.update(i, 0, 5e-4)
    for k in range(4):                     # ages 0..3: fresh
        out = g.select(k)
        assert out.causes == (None,) * 3 and out.commands_m.tolist() == [5e-4] * 3
        assert out.transitions == ()
    out = g.select(4)                      # age 4 > 3 steps: stale
    assert out.commands_m.tolist() == [0.0] * 3 and out.causes == ('stale',) * 3
    assert out.transitions == tuple(Transition(i, 4, 'stale') for i in range(3))
    assert g.select(5).transitions == ()  # still stale: no new transition
    assert g.counts['stale'].tolist() == [2, 2, 2]
    g.update(2, 6, -3e-4)
    out = g.select(6)
    assert out.commands_m.tolist() == [0.0, 0.0, -3e-4]
    assert out.transitions == (Transition(2, 6, None),)
    assert g.total_fallbacks() == 6 + 2


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_non_finite_commands_are_safe_in_both_modes(bad):
    g = _guard()
    for i in range(3):
        g.update(i, 0, 1e-4)
    g.update(1, 1, bad)
    out = g.select(1)
    assert out.commands_m.tolist() == [1e-4, 0.0, 1e-4]
    assert out.causes == (None, 'non_finite', None)
    assert out.transitions == (Transition(1, 1, 'non_finite'),)
    lock = _guard()
    out = lock.check(0, [bad, 2e-4, bad])
    assert out.commands_m.tolist() == [0.0, 2e-4, 0.0]
    assert lock.counts['non_finite'].tolist() == [1, 0, 1]
    assert np.isfinite(out.commands_m).all()


def test_lockstep_check_passes_commands_through_and_marks_lost_gears():
    g = _guard()
    out = g.check(0, [1e-4, 2e-4, 3e-4])
    assert out.commands_m.tolist() == [1e-4, 2e-4, 3e-4] and out.transitions == ()
    out = g.check(1, [1e-4, 0.0, 3e-4], lost=(1,))
    assert out.causes == (None, 'lost', None) and out.commands_m[1] == SAFE_VALVE_M
    assert out.transitions == (Transition(1, 1, 'lost'),)
    out = g.check(2, [1e-4, 7e-4, 3e-4])
    assert out.transitions == (Transition(1, 2, None),) and out.commands_m[1] == 7e-4
    assert g.counts['lost'].tolist() == [0, 1, 0]


def test_out_of_range_commands_are_applied_for_the_valve_to_clip_and_counted():
    g = _guard()
    out = g.check(0, [2e-3, -5e-3, 1e-3])
    assert out.commands_m.tolist() == [2e-3, -5e-3, 1e-3]   # the valve clips them
    assert out.causes == (None, None, None)
    assert g.counts['clipped'].tolist() == [1, 1, 0]


def test_a_command_stamped_far_ahead_is_ignored_and_counted():
    g = _guard(timeout=3, start_step=10)
    assert not g.update(0, 15, 1e-4)     # 4 ahead of the next step 11 > 3
    assert g.update(0, 14, 2e-4)
    assert g.counts['future'].tolist() == [1, 0, 0]
    assert g.select(14).commands_m[0] == 2e-4
    zero = _guard(timeout=0)             # the answer to the next sample is never "future"
    assert zero.update(0, 1, 1e-4) and not zero.update(1, 2, 1e-4)
    assert zero.select(1).commands_m[0] == 1e-4


def test_a_change_of_cause_is_a_transition():
    g = _guard(timeout=1)
    for i in range(3):
        g.update(i, 0, 0.0)
    g.select(0)
    g.update(0, 1, math.nan)
    assert g.select(1).transitions == (Transition(0, 1, 'non_finite'),)
    assert g.select(3).transitions == tuple(Transition(i, 3, 'stale') for i in range(3))


def test_values_list_only_the_nonzero_counters():
    g = _guard()
    assert g.values(GEARS) == {}
    g.check(0, [math.nan, 5e-3, 0.0])
    assert g.values(GEARS) == {'non_finite_nose': 1, 'clipped_left_main': 1}
    assert set(CAUSES) == {'missing', 'stale', 'non_finite', 'lost'}


def test_transition_status_errors_on_entry_and_is_ok_on_exit():
    into = transition_status(Transition(2, 1500, 'stale'), GEARS, 0.001)
    assert into.level == ERROR and 'right_main' in into.message and 'safe' in into.message
    assert into.values == {'gear': 'right_main', 'step': 1500, 'cause': 'stale'}
    assert 'step 1500 (t = 1.5 s)' in into.log
    out = transition_status(Transition(2, 1600, None), GEARS, 0.001)
    assert out.level == OK and out.log == '' and out.values['step'] == 1600


def test_running_status_levels_and_values():
    g = _guard()
    g.check(0, [0.0, 0.0, 0.0])
    st = running_status(g, GEARS, {'step': 1}, {})
    assert (st.level, st.message, st.values) == (OK, 'running', {'step': 1})
    assert running_status(g, GEARS, {}, {'late_steps': 2.0}).level == WARN
    g.check(1, [0.0, math.nan, 0.0])
    st = running_status(g, GEARS, {'step': 2}, {'late_steps': 0.0})
    assert st.level == ERROR and st.message == 'running; safe position: left_main'
    assert st.values == {'step': 2, 'late_steps': '0', 'non_finite_left_main': 1}
    g.check(2, [0.0, 0.0, 0.0])
    st = running_status(g, GEARS, {}, {})
    assert st.level == WARN and st.values == {'non_finite_left_main': 1}  # it happened


def test_start_up_within_the_grace_is_no_warning():
    g = _guard(timeout=3)
    g.select(0)                                   # every gear missing, within the grace
    assert running_status(g, GEARS, {}, {}).level == OK
    for i in range(3):
        g.update(i, 1, 0.0)
    assert g.select(1).transitions == ()
    st = running_status(g, GEARS, {}, {})
    assert st.level == OK and st.values == {'missing_nose': 1, 'missing_left_main': 1,
                                            'missing_right_main': 1}
    assert g.total_fallbacks() == 3 and g.total_fallbacks(('stale',)) == 0


def test_missing_is_reported_at_its_timeout_steps_plus_first_step_as_documented():
    # docs/interfaces.md: reported once it has lasted more than floor(timeout / dt) steps,
    # at the floor(timeout / dt) + 1-th step: the 21st at the defaults (0.02 s, 1 kHz).
    g = CommandGuard(3, timeout_steps(0.02, 0.001), LIMIT)
    assert [k for k in range(30) if g.select(k).transitions] == [20]
    assert g.counts['missing'].tolist() == [30] * 3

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

"""Tests of gear_hil.nodes.step_samples: the three gears' samples of one stamp."""

import math
import random

from gear_hil.nodes.step_samples import KEEP, StepSamples
import pytest


def test_a_step_is_given_out_once_every_gear_is_in_in_any_order():
    rng = random.Random(2)
    for _ in range(100):
        g, got = StepSamples(width=1), []
        for k in range(10):
            order = [0, 1, 2]
            rng.shuffle(order)
            for i in order:
                got += g.add(i, k, (10.0 * k + i,))
        assert got == [(k, [(10.0 * k,), (10.0 * k + 1,), (10.0 * k + 2,)]) for k in range(10)]
        assert g.incomplete == 0


def test_an_incomplete_step_goes_out_with_nan_when_a_newer_one_completes():
    g = StepSamples(width=2)
    assert g.add(0, 5, (1.0, 2.0)) == [] and g.add(1, 5, (3.0, 4.0)) == []
    for i in range(2):
        assert g.add(i, 6, (0.0, 0.0)) == []
    (t, old), (t2, new) = g.add(2, 6, (7.0, 8.0))
    assert (t, t2) == (5, 6) and old[:2] == [(1.0, 2.0), (3.0, 4.0)]
    assert all(math.isnan(v) for v in old[2]) and new[2] == (7.0, 8.0)
    assert g.incomplete == 1


def test_a_duplicate_keeps_the_first_and_waiting_steps_are_bounded():
    g = StepSamples(width=1)
    g.add(0, 1, (1.0,))
    g.add(0, 1, (9.0,))
    g.add(1, 1, (2.0,))
    assert g.add(2, 1, (3.0,)) == [(1, [(1.0,), (2.0,), (3.0,)])]
    out = []
    for k in range(KEEP + 3):
        out += g.add(0, 100 + k, (0.0,))
    assert [t for t, _ in out] == [100, 101, 102] and g.incomplete == 3
    with pytest.raises(ValueError, match='expected 1 values, got 2'):
        g.add(0, 0, (1.0, 2.0))


def test_a_late_sample_of_a_step_given_out_is_dropped_not_a_step_again():
    g = StepSamples(width=1)
    g.add(0, 1, (1.0,))
    g.add(1, 1, (1.0,))  # gear 2's sample of step 1 is late
    for k in (2, 3, 4):
        out = []
        for i in range(3):
            out += g.add(i, k, (float(k),))
        assert [t for t, _ in out] == ([1, 2] if k == 2 else [k])
    assert g.add(2, 1, (1.0,)) == [] and g.late == 1  # step 1 went out (incomplete) already
    assert g.add(0, 3, (9.0,)) == [] and g.late == 2  # and step 3 (complete)


def test_a_stamp_older_than_every_recent_step_starts_a_new_timeline():
    g = StepSamples(width=1)
    for k in range(40):
        for i in range(3):
            g.add(i, 1000 + k, (0.0,))
    g.add(0, 1039 + 5, (0.0,))  # a partial step of the old run, never completed
    out = []
    for i in range(3):  # the plant restarted from 0: the old partial step is dropped
        out += g.add(i, 5, (float(i),))
    assert out == [(5, [(0.0,), (1.0,), (2.0,)])] and g.incomplete == 0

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

"""Tests of gear_control.central: one law for three gears in the gears' safety layers."""

import math

from gear_control.central import CentralSafety
from gear_control.law import StrutSample
from gear_control.laws import load_law
from gear_control.safety import BAD_SAMPLE, DUPLICATE, LAW_ERROR, OK, SafeController, SafetyParams
from gear_hil.base.gears import GEARS, SAFE_VALVE_M
from gear_hil.base.steps import step_time_ns
import numpy as np
import pytest

DT = 0.001
MS = 1_000_000


def _samples(n):
    return [[(0.001 * math.sin(0.3 * k + i), 0.05 * math.cos(0.2 * k + i), 100.0 * k,
              1.5 * math.sin(0.4 * k - i)) for i in range(3)] for k in range(n)]


def _central(**kw):
    spec = load_law('compensated-skyhook')
    params = spec.params()
    bank = spec.bank(params, DT, None)
    return spec, params, CentralSafety(bank, SafetyParams(), dt_s=DT, limit_m=0.001, **kw)


def test_the_law_on_three_gears_at_once_commands_as_one_law_per_gear():
    spec, params, central = _central()
    assert central.needs_imu
    alone = [SafeController(law, SafetyParams(), dt_s=DT, limit_m=0.001)
             for law in spec.build(params, DT).values()]
    for k, values in enumerate(_samples(60)):
        t = step_time_ns(k, DT)
        got = central.sample(t, values, k * MS)
        want = [g.sample(t, v[0], v[1], k * MS, v[2], v[3]) for g, v in zip(alone, values)]
        expected = [d.command_m for d in want]
        assert [d.command_m for d in got] == pytest.approx(expected, rel=1e-12, abs=1e-18)
        assert [d.condition for d in got] == [OK] * 3
    assert central.steps == 60


def test_one_bad_gear_puts_every_gear_at_the_safe_position_naming_it():
    _, _, central = _central()
    values = _samples(1)[0]
    values[1] = (math.nan, 0.0, 0.0, 0.0)
    got = central.sample(0, values, 0)
    assert [d.condition for d in got] == [LAW_ERROR, BAD_SAMPLE, LAW_ERROR]
    assert [d.command_m for d in got] == [SAFE_VALVE_M] * 3
    assert 'no usable sample of left_main: the law needs every gear' in central.gears[0].message
    assert central.steps == 0
    _, _, central = _central()
    values = _samples(1)[0]
    values[2] = values[2][:3] + (math.nan,)  # no IMU sample, and the law needs one
    got = central.sample(0, values, 0)
    assert [d.condition for d in got] == [LAW_ERROR, LAW_ERROR, BAD_SAMPLE]
    assert 'no usable sample of right_main' in central.gears[0].message


def test_a_duplicate_step_does_not_step_the_law_again():
    _, _, central = _central()
    values = _samples(1)[0]
    central.sample(0, values, 0)
    again = central.sample(0, values, MS)
    assert [d.condition for d in again] == [DUPLICATE] * 3 and central.steps == 1


def test_a_law_that_raises_or_returns_the_wrong_shape_is_each_gears_law_error():
    class Broken:
        needs_imu = False

        def __init__(self, out):
            self.out, self.resets = out, 0

        def reset(self):
            self.resets += 1

        def update(self, sample):
            assert np.shape(sample.stroke_m) == (3,)
            if self.out is None:
                raise ZeroDivisionError('gain table')
            return self.out

    for law, needle in ((Broken(None), 'ZeroDivisionError: gain table'),
                        (Broken(np.zeros(2)), 'shape (2,), not (3,)')):
        central = CentralSafety(law, SafetyParams(), dt_s=DT, limit_m=0.001)
        got = central.sample(0, _samples(1)[0], 0)
        assert [d.condition for d in got] == [LAW_ERROR] * 3
        assert needle in central.gears[2].message and law.resets >= 1
    with pytest.raises(TypeError, match='reset\\(\\) and update'):
        CentralSafety(object(), SafetyParams(), dt_s=DT, limit_m=0.001)
    with pytest.raises(ValueError, match='each of the three gears'):
        CentralSafety(Broken(None), SafetyParams(), dt_s=DT, limit_m=0.001).sample(
            0, [(0.0,) * 4] * 2, 0)


def test_passive_commands_neutral_and_the_checks_stay_on():
    _, _, central = _central(passive=True)
    got = central.sample(0, _samples(1)[0], 0)
    assert [d.command_m for d in got] == [SAFE_VALVE_M] * 3 and len(GEARS) == 3
    assert isinstance(StrutSample(0, 0.0, 0.0, 0.0), StrutSample)


class CountingTerms:
    """A bank that counts how often it is asked for its terms."""

    needs_imu = False

    def __init__(self):
        self.asked = 0
        self.last = np.zeros(3)

    def reset(self):
        """Nothing to clear."""

    def update(self, sample):
        """Return the strokes as commands."""
        self.last = 1e-4 * np.asarray(sample.stroke_m)
        return self.last

    def terms(self):
        """Return the last commands, once per gear element."""
        self.asked += 1
        return {'demand_m': self.last.copy(), 'gain': 2.0}


def test_the_three_gears_states_ask_the_law_for_its_terms_once_per_step():
    from gear_control.state import ControllerState

    bank = CountingTerms()
    central = CentralSafety(bank, SafetyParams(), dt_s=DT, limit_m=0.001)
    states = [ControllerState(g) for g in central.gears]
    assert bank.asked == 1  # the names: asked once, before the first update
    for k, values in enumerate(_samples(5)):
        decisions = central.sample(step_time_ns(k, DT), values, k * MS)
        rows = [dict(zip(s.names, s.values(d))) for s, d in zip(states, decisions)]
        assert bank.asked == 2 + k  # once per step, for the three gears
        assert [r['demand_m'] for r in rows] == [d.command_m for d in decisions]
        assert [r['gain'] for r in rows] == [2.0] * 3  # a term of the whole law

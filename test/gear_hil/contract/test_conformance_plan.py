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

"""Tests of gear_hil.contract.conformance_plan: the kit's timeline and limits."""

import math

from gear_hil.base.errors import ParameterError
from gear_hil.contract.conformance_plan import PHASES, Plan
import pytest

RATE = 200.0


def test_plan_phases_and_commands():
    plan = Plan(rate_hz=RATE, warmup_s=1.0, step_s=0.5, hold_s=0.5, loss_s=1.0,
                recover_s=0.5, step_m=0.0005)
    assert plan.bounds() == (0.0, 1.0, 1.5, 2.0, 2.5, 3.5, 4.0)
    assert [plan.phase_at(t) for t in (0.0, 1.0, 1.6, 2.1, 3.0, 3.9, 5.0)] == list(PHASES)
    assert plan.command(0.5) is None and plan.command(4.5) is None
    assert plan.command(1.2) == 0.0005 and plan.command(1.7) == -0.0005
    assert math.isnan(plan.command(3.0))
    assert plan.window('loss') == (2.5, 3.5) and plan.window('relay') == (4.0, 6.0)
    assert plan.dt_s == 0.005


@pytest.mark.parametrize('data, field', [
    ({'duration_s': 4.0}, 'duration_s'),  # the phases need 4.5 s
    ({'gear': 'tail'}, 'gear'),
    ({'rate_hz': 0.0}, 'rate_hz'),
    ({'step_m': -0.001}, 'step_m'),
    ({'limits': {'force_sign': 0.5}}, 'limits.force_sign'),
    ({'limits': {'fallback_time_s': 'soon'}}, 'limits.fallback_time_s'),
])
def test_bad_plans_name_the_field(data, field):
    from gear_hil.base.params import from_mapping

    with pytest.raises(ParameterError) as info:
        from_mapping(Plan, data)
    assert info.value.field == field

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

"""Tests of runway_gen.params: Table 1 and RunwayParams validation."""

import dataclasses

from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
import pytest
from runway_gen.params import ALPHA_RAD_PER_M, GRADES, RunwayParams


def test_table_1_values():
    assert ALPHA_RAD_PER_M == 0.127
    assert list(GRADES) == ['A', 'B', 'C', 'D', 'E']
    assert [g.sigma_m for g in GRADES.values()] == [0.002, 0.004, 0.008, 0.016, 0.032]
    assert [g.phi0_m3 for g in GRADES.values()] == pytest.approx(
        [1e-6, 4e-6, 16e-6, 64e-6, 256e-6], rel=1e-12)


def test_defaults_are_the_grade_d_scenario():
    p = RunwayParams()
    assert (p.grade, p.speed_m_per_s, p.alpha_rad_per_m) == ('D', 18.0, 0.127)
    assert (p.tracks, p.coherence, p.seed, p.sigma_m) == ('independent', 0.0, 0, 0.0)
    assert p.effective_sigma_m == 0.016
    assert p.corner_rad_per_s == pytest.approx(0.127 * 18.0)
    assert p.correlation_time_s == pytest.approx(1.0 / (0.127 * 18.0))


@pytest.mark.parametrize('grade', list(GRADES))
def test_effective_sigma_follows_the_grade(grade):
    assert RunwayParams(grade=grade).effective_sigma_m == GRADES[grade].sigma_m


def test_custom_grade_uses_sigma_m():
    p = RunwayParams(grade='custom', sigma_m=0.01)
    assert p.effective_sigma_m == 0.01


def _field_of(exc_info):
    return exc_info.value.field


@pytest.mark.parametrize('changes, field', [
    ({'grade': 'F'}, 'grade'),
    ({'grade': 'd'}, 'grade'),
    ({'grade': 'custom'}, 'sigma_m'),             # custom needs sigma_m > 0
    ({'grade': 'C', 'sigma_m': 0.01}, 'sigma_m'),  # sigma_m would be silently ignored
    ({'grade': 'custom', 'sigma_m': -0.01}, 'sigma_m'),
    ({'alpha_rad_per_m': 0.0}, 'alpha_rad_per_m'),
    ({'speed_m_per_s': 0.0}, 'speed_m_per_s'),
    ({'speed_m_per_s': float('nan')}, 'speed_m_per_s'),
    ({'tracks': 'coherent'}, 'tracks'),
    ({'coherence': -0.1}, 'coherence'),
    ({'coherence': 1.5}, 'coherence'),
    ({'seed': -1}, 'seed'),
    ({'seed': 1.5}, 'seed'),
])
def test_invalid_values_name_the_field(changes, field):
    with pytest.raises(ParameterError) as exc_info:
        RunwayParams(**changes)
    assert _field_of(exc_info) == field
    assert str(exc_info.value).startswith(field + ':')
    assert isinstance(exc_info.value, ValueError)


def test_from_mapping_validates_and_names_the_field():
    p = from_mapping(RunwayParams, {'grade': 'B', 'speed_m_per_s': 5, 'tracks': 'delayed'})
    assert (p.grade, p.speed_m_per_s, p.tracks) == ('B', 5.0, 'delayed')
    with pytest.raises(ParameterError) as exc_info:
        from_mapping(RunwayParams, {'grade': 'Z'}, 'runway.')
    assert exc_info.value.field == 'runway.grade'
    with pytest.raises(ParameterError) as exc_info:
        from_mapping(RunwayParams, {'grade': 'custom'}, 'runway.')
    assert exc_info.value.field == 'runway.sigma_m'


def test_frozen_and_replace_revalidates():
    p = RunwayParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.seed = 3
    assert p.replace(seed=3).seed == 3
    with pytest.raises(ParameterError):
        p.replace(coherence=2.0)


def test_describe_lists_units():
    rows = {r['name']: r for r in RunwayParams.describe()}
    assert rows['speed_m_per_s']['unit'] == 'm/s'
    assert rows['alpha_rad_per_m']['unit'] == 'rad/m'
    assert rows['grade']['choices'] == ('A', 'B', 'C', 'D', 'E', 'custom')


def test_coherence_weights_have_unit_power():
    for gamma in (0.0, 0.3, 1.0):
        a, b = RunwayParams(coherence=gamma).coherence_weights
        assert a * a + b * b == pytest.approx(1.0)
        assert a * a == pytest.approx(gamma)

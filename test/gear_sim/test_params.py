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

"""Tests of gear_sim.params: Table 2 defaults, validation, YAML loading."""

import math

from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping, load_yaml
from gear_sim.params import ActuatorParams, AirframeParams, PlantParams
import pytest


def test_defaults_are_table_2():
    p = AirframeParams()
    assert (p.fuselage_mass_kg, p.pitch_inertia_kg_m2, p.roll_inertia_kg_m2) == (
        22000.0, 1e5, 65e3)
    assert (p.cg_to_nose_m, p.cg_to_main_m, p.cg_to_left_main_m, p.cg_to_right_main_m) == (
        7.76, 1.94, 3.8425, 3.8425)
    assert p.nose_lateral_offset_m == 0.0
    assert [g.unsprung_mass_kg for g in p.gears] == [130.0, 260.0, 260.0]
    assert [g.strut_stiffness_n_per_m for g in p.gears] == [6.73e5, 4.08e5, 4.08e5]
    assert [g.strut_damping_n_s_per_m for g in p.gears] == [1.43e5, 6.25e5, 6.25e5]
    assert [g.tyre_stiffness_n_per_m for g in p.gears] == [1.59e6] * 3
    assert [g.tyre_damping_n_s_per_m for g in p.gears] == [4066.0] * 3
    assert p.wheelbase_m == pytest.approx(9.70)


@pytest.mark.parametrize('data, field', [
    ({'airframe': {'fuselage_mass_kg': -1.0}}, 'airframe.fuselage_mass_kg'),
    ({'airframe': {'nose': {'strut_stiffness_n_per_m': 0.0}}},
     'airframe.nose.strut_stiffness_n_per_m'),
    ({'airframe': {'left_main': {'unsprung_mass_kg': math.nan}}},
     'airframe.left_main.unsprung_mass_kg'),
    ({'airframe': {'right_main': {'tyre_damping_n_s_per_m': -4.0}}},
     'airframe.right_main.tyre_damping_n_s_per_m'),
    ({'airframe': {'cg_to_nose_m': 'far'}}, 'airframe.cg_to_nose_m'),
    ({'airframe': {'cg_to_nose_m': math.inf}}, 'airframe.cg_to_nose_m'),
    ({'airframe': {'wingspan_m': 30.0}}, 'airframe.wingspan_m'),
    ({'actuator': {'spool_limit_m': 0.0}}, 'actuator.spool_limit_m'),
    ({'actuator': {'force_sign': 2.0}}, 'actuator.force_sign'),
    ({'actuator': {'return_pressure_pa': 30e6}}, 'actuator.return_pressure_pa'),
])
def test_bad_values_name_the_field(data, field):
    with pytest.raises(ParameterError) as info:
        from_mapping(PlantParams, data)
    assert info.value.field == field
    assert str(info.value).startswith(field + ':')


def test_yaml_overrides_keep_other_defaults(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('airframe:\n  fuselage_mass_kg: 30000.0\n  nose:\n    unsprung_mass_kg: 150\n')
    p = from_mapping(PlantParams, load_yaml(f))
    assert p.airframe.fuselage_mass_kg == 30000.0
    assert p.airframe.nose.unsprung_mass_kg == 150.0
    assert isinstance(p.airframe.nose.unsprung_mass_kg, float)
    assert p.airframe.nose.strut_stiffness_n_per_m == 6.73e5
    assert p.actuator == ActuatorParams()


def test_actuator_constants_follow_eqs_15_16():
    a = ActuatorParams()
    flow = 0.6 * 0.02 * 0.001 * math.sqrt((20.7e6 - 0.345e6) / 850.0)
    assert a.max_flow_m3_per_s == pytest.approx(flow, rel=1e-12)
    assert a.max_force_n == pytest.approx(a.force_gain_n_s2_per_m6 * flow * flow, rel=1e-12)
    assert a.force_per_spool_squared_n_per_m2 * 1e-6 == pytest.approx(a.max_force_n, rel=1e-12)


def test_params_are_frozen():
    with pytest.raises(AttributeError):
        AirframeParams().fuselage_mass_kg = 1.0


def test_describe_lists_every_leaf_with_unit_and_description():
    rows = {r['name']: r for r in PlantParams.describe()}
    assert rows['airframe.nose.strut_stiffness_n_per_m']['unit'] == 'N/m'
    assert all(r['description'] for r in rows.values())
    assert len(rows) == 7 + 3 * 5 + 10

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

"""Tests of gear_control.params: paper defaults and validation."""

import dataclasses
import math

from gear_control.params import (ANTI_WINDUP_CHOICES, ControllerParams, MAIN_GAINS, NOSE_GAINS,
                                 PidGains, PidParams)
from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import from_mapping
import pytest


def test_gains_equal_the_papers_table():
    assert (NOSE_GAINS.kp, NOSE_GAINS.ki_per_s, NOSE_GAINS.kd_s) == (0.1, 1.0, 0.0025)
    assert (MAIN_GAINS.kp, MAIN_GAINS.ki_per_s, MAIN_GAINS.kd_s) == (0.6, 190.0, 0.00001)


def test_controller_defaults_use_the_papers_gains_per_gear():
    c = ControllerParams()
    assert c.nose.gains == NOSE_GAINS
    assert c.left_main.gains == MAIN_GAINS
    assert c.right_main.gains == MAIN_GAINS
    assert c.per_gear() == (c.nose, c.left_main, c.right_main)
    assert GEARS == ('nose', 'left_main', 'right_main')
    assert tuple(f.name for f in dataclasses.fields(ControllerParams)) == GEARS


def test_pid_defaults():
    p = PidParams()
    assert p.reference_m == 0.0
    assert p.output_limit_m == 0.001
    assert p.derivative_filter_time_constant_s == 0.0025
    assert p.anti_windup == 'conditional_integration'
    assert p.anti_windup in ANTI_WINDUP_CHOICES


@pytest.mark.parametrize('field', ['kp', 'ki_per_s', 'kd_s'])
@pytest.mark.parametrize('value', [-1e-9, math.nan, math.inf, '1.0', True])
def test_invalid_gain_names_the_field(field, value):
    with pytest.raises(ParameterError) as info:
        PidGains(**{field: value})
    assert info.value.field == field
    assert field in str(info.value)


def test_zero_gains_are_allowed():
    assert PidGains(0.0, 0.0, 0.0).kp == 0.0


@pytest.mark.parametrize('field, value', [
    ('output_limit_m', 0.0),
    ('output_limit_m', -0.001),
    ('output_limit_m', math.nan),
    ('derivative_filter_time_constant_s', -0.001),
    ('derivative_filter_time_constant_s', math.inf),
    ('reference_m', math.nan),
    ('anti_windup', 'back_calculation'),
    ('anti_windup', 1),
])
def test_invalid_pid_params_name_the_field(field, value):
    with pytest.raises(ParameterError) as info:
        PidParams(**{field: value})
    assert info.value.field == field


def test_unfiltered_derivative_is_allowed():
    assert PidParams(derivative_filter_time_constant_s=0.0).derivative_filter_time_constant_s \
        == 0.0


def test_ints_are_coerced_to_float():
    g = PidGains(1, 2, 0)
    assert isinstance(g.kp, float) and isinstance(g.ki_per_s, float)


def test_params_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        NOSE_GAINS.kp = 1.0  # type: ignore[misc]


def test_wrong_nested_type_is_rejected():
    with pytest.raises(ParameterError) as info:
        PidParams(gains=(0.1, 1.0, 0.0025))  # type: ignore[arg-type]
    assert info.value.field == 'gains'


def test_from_mapping_overrides_one_field_and_keeps_the_rest():
    c = from_mapping(ControllerParams, {'nose': {'gains': {'kd_s': 0.003},
                                                 'output_limit_m': 0.002}})
    assert c.nose.gains == PidGains(0.1, 1.0, 0.003)
    assert c.nose.output_limit_m == 0.002
    assert c.left_main == ControllerParams().left_main


@pytest.mark.parametrize('data, field', [
    ({'nose': {'gains': {'kp': -0.1}}}, 'nose.gains.kp'),
    ({'right_main': {'output_limit_m': 0}}, 'right_main.output_limit_m'),
    ({'left_main': {'gains': {'ki_per_s': 'nan'}}}, 'left_main.gains.ki_per_s'),
    ({'nose': {'kp': 0.1}}, 'nose.kp'),
])
def test_from_mapping_names_the_dotted_field(data, field):
    with pytest.raises(ParameterError) as info:
        from_mapping(ControllerParams, data)
    assert info.value.field == field


def test_every_leaf_has_a_description_and_numbers_have_units():
    for row in ControllerParams.describe():
        assert row['description']
        if row['type'] == 'float':
            assert row['unit'], row['name']

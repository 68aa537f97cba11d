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

"""Tests of gear_hil.nodes.param_client (its DDS side: test/gear_hil/cli/test_param.py)."""

from gear_hil.base.errors import CommandLineError
from gear_hil.nodes.param_client import _fit, parse_value
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import get_parameter_value

DOUBLE, STRING = ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_STRING


@pytest.mark.parametrize('text, declared, kind, value', [
    ('1', DOUBLE, DOUBLE, 1.0),              # ros2 param set would refuse an integer
    ('5.8e9', DOUBLE, DOUBLE, 5.8e9),        # a string to YAML 1.1, a float to YAML 1.2
    ('-2.5', DOUBLE, DOUBLE, -2.5),
    ('fast', DOUBLE, STRING, 'fast'),        # left to the node to refuse
    ('1', STRING, ParameterType.PARAMETER_INTEGER, 1),
    ('true', ParameterType.PARAMETER_BOOL, ParameterType.PARAMETER_BOOL, True),
])
def test_a_value_is_parsed_as_ros2_param_and_fitted_to_a_double_losslessly(
        text, declared, kind, value):
    got = _fit(get_parameter_value(text), declared)
    assert got.type == kind
    assert {DOUBLE: got.double_value, STRING: got.string_value,
            ParameterType.PARAMETER_INTEGER: got.integer_value,
            ParameterType.PARAMETER_BOOL: got.bool_value}[kind] == value


@pytest.mark.parametrize('text, kind, value', [
    ('@1', STRING, '@1'),                    # YAML ScannerError: the text, as rclpy's
    ('a: b: c', STRING, 'a: b: c'),          # ParserError case does
    ('!!python/name:os.system', STRING, '!!python/name:os.system'),  # ConstructorError
    ('{a: 1}', STRING, '{a: 1}'),            # a mapping: no parameter type
    ('2026-01-01', STRING, '2026-01-01'),    # a date to YAML
    ('-1e-3', STRING, '-1e-3'),              # YAML 1.1; _fit makes it a double
    (str(2 ** 63 - 1), ParameterType.PARAMETER_INTEGER, 2 ** 63 - 1),
])
def test_any_text_is_a_value_or_the_string_typed(text, kind, value):
    got = parse_value('x', text)
    assert got.type == kind
    assert {DOUBLE: got.double_value, STRING: got.string_value,
            ParameterType.PARAMETER_INTEGER: got.integer_value}[kind] == value


@pytest.mark.parametrize('text', [str(2 ** 63), str(-2 ** 63 - 1), '[1, 99999999999999999999]'])
def test_an_integer_beyond_int64_is_one_line(text):
    with pytest.raises(CommandLineError) as info:
        parse_value('pid.gains.kp', text)
    assert str(info.value) == (f'pid.gains.kp = {text}: an integer beyond the 64 bits of a '
                               'ROS parameter')

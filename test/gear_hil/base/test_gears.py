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

"""The gears and the valve's safe position (gear_hil.base.gears)."""

from gear_hil.base.gears import check_gear, GEARS, SAFE_VALVE_M
import pytest


def test_the_gears_in_array_order():
    assert GEARS == ('nose', 'left_main', 'right_main')


def test_the_safe_position_is_the_neutral_spool():
    assert SAFE_VALVE_M == 0.0 and isinstance(SAFE_VALVE_M, float)


@pytest.mark.parametrize('gear', GEARS)
def test_check_gear_returns_a_known_gear(gear):
    assert check_gear(gear) == gear


@pytest.mark.parametrize('bad', ['tail', 'Nose', 'left', '', 'nose '])
def test_an_unknown_gear_is_a_value_error_naming_it_and_the_gears(bad):
    with pytest.raises(ValueError, match='unknown gear') as err:
        check_gear(bad)
    assert repr(bad) in str(err.value) and 'nose, left_main, right_main' in str(err.value)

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

"""Tests of runway_gen.base: the RunwayBlock result object and argument checks."""

from gear_hil.base.errors import ParameterError
import numpy as np
import pytest
from runway_gen.base import check_n_steps, check_positive, RunwayBlock, RunwaySource
from runway_gen.generator import RunwayGenerator
from runway_gen.params import RunwayParams


def test_block_times_and_read_only_arrays():
    z = np.arange(12.0).reshape(4, 3)
    block = RunwayBlock(z, z / 2, start_step=10, dt_s=0.5)
    assert block.n_steps == 4 and block.t0_s == 5.0
    np.testing.assert_allclose(block.time_s, [5.0, 5.5, 6.0, 6.5])
    with pytest.raises(ValueError):
        block.elevation_m[0, 0] = 1.0


def test_generator_is_a_runway_source():
    assert isinstance(RunwayGenerator(RunwayParams(), 0.001, 9.7), RunwaySource)


def test_checks():
    assert check_n_steps(3) == 3
    with pytest.raises((ValueError, TypeError)):
        check_n_steps(-1)
    with pytest.raises((ParameterError, ValueError)):
        check_positive('dt_s', 0.0)

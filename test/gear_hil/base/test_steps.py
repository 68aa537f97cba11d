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

"""Step stamps t_k = round(k dt) ns and their inverse (gear_hil.base.steps)."""

from gear_hil.base.steps import step_of, step_time_ns
from hypothesis import given, strategies as st
import pytest


@pytest.mark.parametrize('k, dt_s, t_ns', [(0, 0.001, 0), (1, 0.001, 1_000_000),
                                           (3, 0.002, 6_000_000), (1000, 0.001, 10**9),
                                           (7, 1e-6, 7000)])
def test_stamps_are_whole_nanoseconds(k, dt_s, t_ns):
    assert step_time_ns(k, dt_s) == t_ns and isinstance(step_time_ns(k, dt_s), int)


def test_a_stamp_is_rounded_to_the_nearest_nanosecond():
    # 0.1 ms steps: 3 * 0.0001 * 1e9 is 300000.00000000006 in floating point.
    assert step_time_ns(3, 0.0001) == 300_000


@given(st.integers(0, 10**9), st.sampled_from([1e-6, 1e-4, 0.0005, 0.001, 0.002, 0.01, 0.1]))
def test_step_of_inverts_step_time_ns(k, dt_s):
    assert step_of(step_time_ns(k, dt_s), dt_s) == k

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

"""The paper's published numbers (gear_hil.analysis.published) agree with themselves."""

from gear_hil.analysis import published
import pytest


@pytest.mark.parametrize('key', sorted(published.GRADE_D_18_REDUCTION_PCT))
def test_the_quoted_reductions_follow_from_table_3(key):
    passive, active = published.GRADE_D_18[key]
    quoted = published.GRADE_D_18_REDUCTION_PCT[key]
    assert 100.0 * (passive - active) / passive == pytest.approx(quoted, abs=0.05)


def test_every_value_is_a_positive_pair_with_active_below_passive():
    tables = [published.GRADE_D_18, *published.SPEED_5.values()]
    for table in tables:
        for key, (passive, active) in table.items():
            assert 0.0 < active <= passive, key
    assert sorted(published.SPEED_5) == ['B', 'C', 'E']

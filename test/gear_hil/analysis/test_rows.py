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

"""Tests of gear_hil.analysis.rows: the shared RMS table rows and the dotted-key lookup."""

from gear_hil.analysis import signals as analysis
from gear_hil.analysis.rows import get, ROWS
from gear_hil.cli import simulate as cli
import pytest


def test_rows_name_analysis_responses_with_their_units():
    assert len(ROWS) == 9 and len({k for k, _, _ in ROWS}) == 9
    for key, label, unit in ROWS:
        assert key in analysis.RESPONSES, key
        assert analysis.SIGNALS[analysis.RESPONSES[key]][3] == unit, key
        assert label
    assert [k for k, _, _ in ROWS] == [k for k in analysis.RESPONSES
                                       if not k.startswith('active_force.')]


def test_get_follows_dotted_keys():
    table = {'bounce_accel': 1.5, 'strut_travel': {'nose': 2.5}}
    assert get(table, 'bounce_accel') == 1.5
    assert get(table, 'strut_travel.nose') == 2.5
    with pytest.raises(KeyError):
        get(table, 'strut_travel.left_main')


def test_cli_uses_the_shared_rows():
    assert cli.ROWS is ROWS and cli._get is get

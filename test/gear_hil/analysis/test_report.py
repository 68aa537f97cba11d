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

"""Tests of gear_hil.analysis.report and ``gear-hil report``: table, report.md, bad input."""


from gear_hil.analysis.report import comparison_table, recording_table, reduction_pct, TableRow
from gear_hil.analysis.rows import get as _get, ROWS
from gear_hil.analysis.runs import analysed, read_recording
from gear_hil.analysis.signals import analyze, load, rms_table
import numpy as np
import pytest


def test_table_is_the_analysis_of_each_file(runs):
    # One decode per file: the table's RMS are gear_hil.analysis.signals's statistics of that
    # file (what `gear-hil analyze --settle 1` reports), and agree with rms_table.
    table = recording_table(analysed(read_recording(runs['passive']), 1.0),
                            analysed(read_recording(runs['active']), 1.0))
    ref = {m: analyze(load(runs[m]), settle_s=1.0) for m in ('passive', 'active')}
    assert [r.key for r in table] == [k for k, _, _ in ROWS]
    for row in table:
        assert row.passive == ref['passive'].stats[row.key].rms, row.key
        assert row.active == ref['active'].stats[row.key].rms, row.key
        assert row.passive == pytest.approx(_get(rms_table(runs['passive'], 1.0), row.key),
                                            rel=1e-12)


def test_reduction_formula_by_hand():
    row = comparison_table({'bounce_accel': 2.0, 'pitch_accel': 1.0, 'roll_accel': 1.0,
                            'bounce_disp': 1.0, 'pitch_disp': 1.0, 'roll_disp': 1.0,
                            'strut_travel': {'nose': 1.0, 'left_main': 4.0, 'right_main': 1.0}},
                           {'bounce_accel': 0.5, 'pitch_accel': 1.0, 'roll_accel': 3.0,
                            'bounce_disp': 1.0, 'pitch_disp': 1.0, 'roll_disp': 1.0,
                            'strut_travel': {'nose': 1.0, 'left_main': 1.0, 'right_main': 1.0}})
    by_key = {r.key: r for r in row}
    assert by_key['bounce_accel'].reduction_pct == 75.0          # 100 (1 - 0.5 / 2)
    assert by_key['roll_accel'].reduction_pct == -200.0          # tripled: an increase
    assert by_key['strut_travel.left_main'].reduction_pct == 75.0
    assert np.isnan(TableRow('x', 'x', 'm', 0.0, 1.0).reduction_pct)
    np.testing.assert_allclose(reduction_pct([1.0, 2.0], [0.5, 3.0]), [50.0, -50.0])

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


from gear_hil.analysis.report import (comparison_rows, comparison_table, ComparisonRow,
                                      recording_table, reduction_pct, run_label, TableRow,
                                      write_comparison)
from gear_hil.analysis.rows import get as _get, ROWS
from gear_hil.analysis.runs import analysed, read_recording, ReportError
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


def test_a_comparison_row_holds_each_active_run_and_its_reduction(runs):
    passive = analysed(read_recording(runs['passive']), 1.0)
    active = analysed(read_recording(runs['active']), 1.0)
    rows = comparison_rows(passive, [active, passive])
    pair = recording_table(passive, active)
    assert [r.key for r in rows] == [r.key for r in pair]
    for row, ref in zip(rows, pair):
        assert row.actives == (ref.active, ref.passive) and row.passive == ref.passive
        assert row.reductions_pct[0] == ref.reduction_pct and row.reductions_pct[1] == 0.0
    assert ComparisonRow('x', 'x', 'm', 2.0, (1.0, 3.0)).reductions_pct == (50.0, -50.0)
    assert run_label(active) == 'pid' and run_label(passive) == 'passive'


def test_a_comparison_needs_an_active_run_and_a_new_folder(runs, tmp_path):
    with pytest.raises(ReportError, match='at least one active run'):
        write_comparison(runs['passive'], {}, tmp_path / 'c')
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('')
    with pytest.raises(ReportError, match='is not empty'):
        write_comparison(runs['passive'], {'pid': runs['active']}, tmp_path / 'full')

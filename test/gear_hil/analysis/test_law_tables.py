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

"""Tests of gear_hil.analysis.law_tables: the tables of the laws section."""

import re

from gear_hil.analysis.law_study import (DELAYS_S, GAIN_FACTORS, LAWS, SIZING_FORCES_N,
                                         VALVE_LAGS_S)
from gear_hil.analysis.law_tables import (actuation_table, RIDE_COLUMNS, ride_table,
                                          robustness_table, sizing_table, UNSTABLE_MARK)
import numpy as np


def _cells(line):
    return [c.strip() for c in re.split(r'(?<!\\)\|', line)[1:-1]]


def _check(text, columns, rows):
    lines = text.splitlines()
    assert len(lines) == rows + 2
    assert lines[1] == '|' + ' --- |' * columns
    assert all(len(_cells(line)) == columns for line in lines)
    return [_cells(line) for line in lines[2:]]


def test_the_ride_table_has_the_passive_values_and_each_laws_reductions(fake_laws):
    _, _, laws = fake_laws('laws')
    d = laws.scenario('D')
    rows = _check(ride_table(d), len(RIDE_COLUMNS) + 2, 1 + len(LAWS))
    assert rows[0][0] == 'passive, RMS' and rows[0][-1] == ''
    p = d.passive.get('bounce_accel')
    assert rows[0][1] == f'{p.mean():.4g} ± {p.std(ddof=1):.2g}'
    assert [r[0] for r in rows[1:]] == [f'`{law}`' for law in LAWS]
    lqr = rows[1 + LAWS.index('lqr')]
    wk = d.reduction('lqr', 'wk_bounce')
    assert lqr[4] == f'{wk.mean():.1f} ± {wk.std(ddof=1):.2g} %'
    cut = int(np.sum(d.reduction('lqr', 'bounce_accel') > 0))
    assert lqr[-1] == f'{cut} of {len(wk)}'


def test_the_actuation_table_gives_each_gear_in_si_multiples(fake_laws):
    _, _, laws = fake_laws('laws')
    d = laws.scenario('D')
    rows = _check(actuation_table(d), 6, 1 + len(LAWS))
    assert rows[0][3:] == ['0', '0', '']                  # passive: no force, no limit
    stats = d.laws['skyhook']
    sky = rows[1 + LAWS.index('skyhook')]
    travel = [float(v) for v in sky[1].split(' / ')]
    np.testing.assert_allclose(travel, [np.mean(stats.rms['strut_travel'][g]) * 1e3
                                        for g in ('nose', 'left_main', 'right_main')],
                               rtol=5e-3)
    force = [float(v) for v in sky[3].split(' / ')]
    np.testing.assert_allclose(force, [np.mean(stats.force_rms_n[g]) / 1e3
                                       for g in ('nose', 'left_main', 'right_main')],
                               rtol=5e-3)


def test_a_diverged_run_is_named_in_every_column(fake_laws):
    from dataclasses import replace

    _, _, laws = fake_laws('laws')
    d = laws.scenario('D')
    broken = replace(d, laws={**d.laws, 'lqr': None})
    line = ride_table(broken).splitlines()[2 + 1 + LAWS.index('lqr')]
    assert _cells(line)[1:] == ['diverged'] * (len(RIDE_COLUMNS) + 1)
    line = actuation_table(broken).splitlines()[2 + 1 + LAWS.index('lqr')]
    assert _cells(line)[1:] == ['diverged'] * 5


def test_the_robustness_table_marks_unstable_and_diverged_cells(fake_laws):
    _, _, laws = fake_laws('laws_unstable')
    rows = _check(robustness_table(laws, 'compensated-skyhook'), 2 + len(GAIN_FACTORS),
                  len(VALVE_LAGS_S) * len(DELAYS_S))
    assert [(r[0], r[1]) for r in rows] == [(f'{lag * 1e3:g}', f'{d * 1e3:g}')
                                            for lag in VALVE_LAGS_S for d in DELAYS_S]
    corner = rows[(len(VALVE_LAGS_S) - 1) * len(DELAYS_S)][-1]
    assert corner == 'diverged' + UNSTABLE_MARK
    assert sum(UNSTABLE_MARK in c for r in rows for c in r) == 1
    cell = laws.cell('compensated-skyhook', 0.8, 0.0, 0.0).bounce_reduction
    assert rows[0][2] == f'{cell.mean():.1f} ± {cell.std(ddof=1):.2g} %'


def test_the_sizing_table_has_a_row_per_force_and_a_column_per_law(fake_laws):
    _, _, laws = fake_laws('laws')
    rows = _check(sizing_table(laws, 'D', LAWS), 1 + len(LAWS), len(SIZING_FORCES_N))
    assert [r[0] for r in rows] == [f'{f / 1e3:g}' for f in SIZING_FORCES_N]
    assert rows[-1][1 + LAWS.index('pid')] == 'diverged'   # the fake PID's last point

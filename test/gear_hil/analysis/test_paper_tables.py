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

"""Tests of gear_hil.analysis.paper_tables: every table of the paper page."""

import re

from gear_hil.analysis import published as paper
from gear_hil.analysis.paper_tables import (at_limit_table, constants_tables, paper_reduction,
                                            paper_tables, reductions_table, scenario_table,
                                            sensitivity_table)
from gear_hil.analysis.rows import ROWS
from gear_hil.analysis.study import FACTORS, SCENARIOS, SWEEP


def _tables(text):
    """Each markdown table of ``text``, as lists of lines."""
    tables, current = [], []
    for line in text.splitlines() + ['']:
        if line.startswith('|'):
            current.append(line)
        elif current:
            tables.append(current)
            current = []
    return tables


def _cells(line):
    return re.split(r'(?<!\\)\|', line)[1:-1]


def _check(table, columns, rows):
    assert len(table) == rows + 2
    assert table[1] == '|' + ' --- |' * columns
    for line in table:
        assert len(_cells(line)) == columns, line


def test_every_table_of_a_study_has_its_columns_on_every_line(fake):
    study, _ = fake('raises')
    for result in study.scenarios:
        (table,) = _tables(scenario_table(result))
        _check(table, 7, len(ROWS))
    (table,) = _tables(at_limit_table(study))
    _check(table, 4, len(SCENARIOS))
    (table,) = _tables(reductions_table(study))
    _check(table, 11, len(SCENARIOS))
    (table,) = _tables(sensitivity_table(study))
    _check(table, 9, len(SWEEP) * len(FACTORS))
    grade_d, speed_5 = _tables(paper_tables())
    _check(grade_d, 5, len(paper.GRADE_D_18))
    _check(speed_5, 8, len(paper.SPEED_5))
    actuator, controller = _tables(constants_tables(study.base))
    _check(controller, 7, 3)
    assert all(len(_cells(line)) == 4 for line in actuator)


def test_cells_the_paper_does_not_give_are_empty_or_named(fake):
    study, _ = fake('raises')
    b5 = study.scenario('B')
    pitch = next(ln for ln in scenario_table(b5).splitlines()
                 if ln.startswith('| pitch acceleration'))
    assert pitch.endswith(' |  |  |  |')                  # no paper values at 5 m/s
    bounce = next(ln for ln in scenario_table(b5).splitlines()
                  if ln.startswith('| bounce acceleration'))
    assert bounce.endswith(f'| 0.3752 | 0.2035 | {paper_reduction((0.3752, 0.2035))} |')
    assert 'not given' in reductions_table(study)
    assert paper_reduction(None) == '' and paper_reduction((2.0, 1.0)) == '50.0 %'
    derived = [ln for ln in constants_tables(study.base).splitlines() if 'full travel' in ln]
    assert len(derived) == 2 and all(ln.endswith(' | |') for ln in derived)


def test_a_diverged_sweep_point_is_named_in_every_column(fake):
    study, _ = fake('raises')
    rows = list(sensitivity_table(study).splitlines()[2:])
    ka_10 = next(r for r in rows if r.startswith('| valve force gain ka | ×10 |'))
    assert ka_10.count('| diverged') == 5
    assert sum('diverged' in r for r in rows) == 2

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

"""The tables of the laws section of the paper page, as markdown.

Per scenario the ride and the actuation of every law, the robustness grid of each law and
the valve-sizing curve; each cell is a mean ± sd over the seeds of a
:class:`gear_hil.analysis.law_study.LawStudy`.
"""

from __future__ import annotations

from gear_hil.analysis.law_study import (DELAYS_S, GAIN_FACTORS, LawScenario, LawStudy,
                                         SIZING_FORCES_N, VALVE_LAGS_S)
from gear_hil.analysis.paper_tables import ms
from gear_hil.analysis.study import ModeStats
from gear_hil.base.gears import GEARS
from gear_hil.base.tables import markdown_table
import numpy as np

#: The ride columns: (key of LawScenario.reduction, header).
RIDE_COLUMNS = (('bounce_accel', 'bounce accel.'), ('pitch_accel', 'pitch accel.'),
                ('roll_accel', 'roll accel.'), ('wk_bounce', 'Wk bounce accel.'),
                ('bounce_disp', 'bounce disp.'))
DIVERGED = 'diverged'
#: A robustness cell whose linearised loop is unstable is marked with this.
UNSTABLE_MARK = ' (lin. unstable)'


def _gears(values, scale: float, spec: str = '.3g') -> str:
    """``nose / left main / right main`` means over the seeds, each scaled."""
    return ' / '.join(format(float(np.mean(values[g])) * scale, spec) for g in GEARS)


def ride_table(result: LawScenario) -> str:
    """Each law's reductions (%) on one scenario, with the passive RMS values above them."""
    p = result.passive
    rows = [('passive, RMS', *(ms(p.get(k), '.4g') for k in
                               ('bounce_accel', 'pitch_accel', 'roll_accel')),
             ms(p.wk_bounce_m_per_s2, '.4g'), ms(p.get('bounce_disp'), '.4g'), '')]
    for law, stats in result.laws.items():
        if stats is None:
            rows.append((f'`{law}`', *([DIVERGED] * (len(RIDE_COLUMNS) + 1))))
            continue
        bounce = result.reduction(law, 'bounce_accel')
        rows.append((f'`{law}`', *(ms(result.reduction(law, k), '.1f', pct=True)
                                   for k, _ in RIDE_COLUMNS),
                     f'{int(np.sum(bounce > 0))} of {len(bounce)}'))
    return markdown_table(('run', *(h for _, h in RIDE_COLUMNS), 'seeds with less bounce'),
                          rows)


def _actuation_row(label: str, stats: ModeStats, active: bool) -> tuple[str, ...]:
    travel = stats.rms['strut_travel']
    cells = [_gears(travel, 1e3), _gears(stats.peak_strut_m, 1e3)]
    if active:
        cells += [_gears(stats.force_rms_n, 1e-3), _gears(stats.peak_force_n, 1e-3),
                  _gears(stats.at_limit, 100.0, '.1f')]
    else:
        cells += ['0', '0', '']
    return (label, *cells)


def actuation_table(result: LawScenario) -> str:
    """Strut travel, active force and time at the spool limit of each law on one scenario."""
    rows = [_actuation_row('passive', result.passive, False)]
    for law, stats in result.laws.items():
        rows.append((f'`{law}`', *([DIVERGED] * 5)) if stats is None else
                    _actuation_row(f'`{law}`', stats, True))
    return markdown_table(('run', 'RMS strut travel (mm)', 'peak strut travel (mm)',
                           'RMS active force (kN)', 'peak active force (kN)',
                           'time at spool limit (%)'), rows)


def robustness_table(study: LawStudy, law: str) -> str:
    """Bounce reduction (%) of ``law`` at D@18 over valve lag × delay (rows) and valve gain."""
    rows = []
    for lag in VALVE_LAGS_S:
        for delay in DELAYS_S:
            cells = []
            for k in GAIN_FACTORS:
                cell = study.cell(law, k, lag, delay)
                text = (DIVERGED if cell.bounce_reduction is None else
                        ms(cell.bounce_reduction, '.1f', pct=True))
                if cell.linear_stable is False:
                    text += UNSTABLE_MARK
                cells.append(text)
            rows.append((f'{lag * 1e3:g}', f'{delay * 1e3:g}', *cells))
    return markdown_table(('valve lag (ms)', 'delay (ms)',
                           *(f'plant valve ×{k:g}' for k in GAIN_FACTORS)), rows)


def sizing_table(study: LawStudy, grade: str, laws) -> str:
    """Bounce reduction (%) against the force at full travel, one column per law."""
    rows = []
    for i, force in enumerate(SIZING_FORCES_N):
        cells = []
        for law in laws:
            point = study.curve(law, grade)[i]
            cells.append(DIVERGED if point.bounce_reduction is None else
                         ms(point.bounce_reduction, '.1f', pct=True))
        rows.append((f'{force / 1e3:g}', *cells))
    return markdown_table(('force at full travel (kN)', *(f'`{law}`' for law in laws)), rows)

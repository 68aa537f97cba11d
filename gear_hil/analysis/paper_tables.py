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

"""Every table of the paper page (gear_hil.analysis.paper_page), as markdown.

The paper's own values (Table 3), ours against the paper per scenario, the reductions side
by side, the valves at their limit, the actuator and controller constants and the
sensitivity sweep; each cell is a mean ± sd over the seeds of a
:class:`gear_hil.analysis.study.PaperStudy`.
"""

from __future__ import annotations

from gear_hil.analysis import published as paper
from gear_hil.analysis.report import reduction_pct
from gear_hil.analysis.study import PaperStudy, Scenario, ScenarioResult, SWEEP
from gear_hil.base.tables import markdown_table
from gear_hil.sim.simulate import SimConfig
import numpy as np


def ms(values, spec: str = '.4g', pct: bool = False) -> str:
    """``mean ± sd`` over seeds (the sd only with more than one seed)."""
    v = np.atleast_1d(np.asarray(values, float))
    text = format(float(v.mean()), spec)
    if len(v) > 1:
        text += f' ± {float(v.std(ddof=1)):.2g}'
    return text + (' %' if pct else '')


def _paper_ref(scenario: Scenario, key: str) -> tuple[float, float] | None:
    return scenario.paper_values.get(key.split('.')[0])


def paper_reduction(ref: tuple[float, float] | None) -> str:
    """Return the paper's reduction of a (passive, active) pair, ``54.9 %``; '' if none."""
    return f'{float(reduction_pct(*ref)):.1f} %' if ref else ''


def scenario_table(result: ScenarioResult) -> str:
    """Ours (mean ± sd) and the paper's values of one scenario, as a markdown table."""
    from gear_hil.analysis.rows import ROWS

    rows = []
    for key, label, unit in ROWS:
        ref = _paper_ref(result.scenario, key)
        paper_cols = ((f'{ref[0]:g}', f'{ref[1]:g}', paper_reduction(ref)) if ref else
                      ('', '', ''))
        rows.append((f'{label} ({unit})', ms(result.passive.get(key)),
                     ms(result.active.get(key)), ms(result.reduction(key), '.1f', pct=True),
                     *paper_cols))
    return markdown_table(('response', 'passive', 'active', 'reduction', 'paper passive',
                           'paper active', 'paper reduction'), rows)


REDUCTION_COLUMNS = (('bounce_accel', 'bounce accel.'), ('pitch_accel', 'pitch accel.'),
                     ('roll_accel', 'roll accel.'), ('bounce_disp', 'bounce disp.'),
                     ('strut_travel.left_main', 'strut travel (left main)'))


def at_limit_table(study: PaperStudy) -> str:
    """Return the share of time each valve spends at its limit, active runs, per scenario."""
    rows = []
    for res in study.scenarios:
        share = res.active.at_limit
        rows.append((res.scenario.label, *(ms(100.0 * share[g], '.1f', pct=True) for g in
                                           ('nose', 'left_main', 'right_main'))))
    return markdown_table(('scenario', 'nose', 'left main', 'right main'), rows)


def reductions_table(study: PaperStudy) -> str:
    """Reductions (%) of every scenario, ours beside the paper's."""
    header = ['scenario']
    for _, label in REDUCTION_COLUMNS:
        header += [f'{label}: ours', 'paper']
    rows = []
    for res in study.scenarios:
        cells = [res.scenario.label]
        for key, _ in REDUCTION_COLUMNS:
            ref = _paper_ref(res.scenario, key)
            cells += [ms(res.reduction(key), '.1f', pct=True),
                      paper_reduction(ref) or 'not given']
        rows.append(cells)
    return markdown_table(header, rows)


def paper_tables() -> str:
    """Table 3 of the paper (both parts), from gear_hil.analysis.published."""
    d = paper.GRADE_D_18
    labels = {'bounce_accel': 'bounce acceleration (m/s²)',
              'pitch_accel': 'pitch acceleration (rad/s²)',
              'roll_accel': 'roll acceleration (rad/s²)',
              'bounce_disp': 'bounce displacement (m)',
              'pitch_disp': 'pitch displacement (rad)', 'roll_disp': 'roll displacement (rad)',
              'strut_travel': 'shock-strut travel (m)'}
    rows = []
    for key, label in labels.items():
        quoted = paper.GRADE_D_18_REDUCTION_PCT.get(key)
        rows.append((label, f'{d[key][0]:g}', f'{d[key][1]:g}', paper_reduction(d[key]),
                     f'{quoted:.2f} %' if quoted is not None else ''))
    grade_d = markdown_table(('response', 'passive', 'active', 'reduction (computed)',
                              'reduction (quoted)'), rows)
    rows = []
    for grade, v in paper.SPEED_5.items():
        a, u, s = v['bounce_accel'], v['bounce_disp'], v['strut_travel']
        rows.append((grade, f'{a[0]:g}', f'{a[1]:g}', paper_reduction(a),
                     f'{u[0] * 1e3:.2f}', f'{u[1] * 1e3:.2f}', f'{s[0] * 1e3:.2f}',
                     f'{s[1] * 1e3:.2f}'))
    speed_5 = markdown_table(('grade', 'accel. passive (m/s²)', 'active', 'reduction',
                              'displacement passive (mm)', 'active',
                              'strut travel passive (mm)', 'active'), rows)
    return '\n'.join(['Grade D, 18 m/s (RMS; strut travel as printed, gear not stated):', '',
                      grade_d, '', '5 m/s (RMS):', '', speed_5])


def constants_tables(base: SimConfig) -> str:
    """Return the actuator and controller constants used, with units and descriptions."""
    from gear_hil.base.params import describe_values

    act = base.plant.actuator
    rows = []
    for row in describe_values(act):
        text = row['description'].replace('|', '\\|')
        rows.append((row['name'], f'{row["default"]:g}', row['unit'] or '-', text))
    rows += [('derived: K = ka (Cd w)² Δp / ρ', f'{act.force_per_spool_squared_n_per_m2:.4g}',
              'N/m²', 'Q = sign K l \\|l\\|'),
             ('derived: flow at full travel', f'{act.max_flow_m3_per_s * 6e4:.4g}', 'L/min',
              None),
             ('derived: force at full travel', f'{act.max_force_n:.4g}', 'N', None)]
    actuator = markdown_table(('actuator constant', 'value', 'unit', 'meaning'), rows)
    rows = []
    for g in ('nose', 'left_main', 'right_main'):
        p = getattr(base.controller, g)
        rows.append((g, f'{p.gains.kp:g}', f'{p.gains.ki_per_s:g}', f'{p.gains.kd_s:g}',
                     f'{p.output_limit_m * 1e3:g}',
                     f'{p.derivative_filter_time_constant_s * 1e3:g}', f'{p.anti_windup}'))
    controller = markdown_table(('controller (per gear)', 'kp (m/m)', 'ki (1/s)', 'kd (s)',
                                 'output limit (mm)', 'derivative filter Tf (ms)',
                                 'anti-windup'), rows)
    return '\n'.join([actuator, '', controller])


SWEEP_COLUMNS = (('bounce_accel', 'bounce accel.'), ('pitch_accel', 'pitch accel.'),
                 ('roll_accel', 'roll accel.'), ('bounce_disp', 'bounce disp.'),
                 ('strut_travel.left_main', 'left-main strut travel'))


def sensitivity_table(study: PaperStudy) -> str:
    """Reductions at grade D, 18 m/s as each swept constant is scaled."""
    d18 = study.scenario('D')
    rows = []
    for case in study.sensitivity:
        if case.active is None:
            cells = ['diverged'] * len(SWEEP_COLUMNS)
        else:
            cells = [ms(reduction_pct(d18.passive.get(k), case.active.get(k)), '.1f', True)
                     for k, _ in SWEEP_COLUMNS]
        rows.append((SWEEP[case.constant][0], f'×{case.factor:g}', case.value,
                     f'{case.max_force_n / 1e3:.3g}', *cells))
    return markdown_table(('constant', 'factor', 'value', 'force at full travel (kN)',
                           *(label for _, label in SWEEP_COLUMNS)), rows)

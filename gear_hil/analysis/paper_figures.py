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

"""The figures of the paper page: seed 0 of every scenario and the sensitivity sweep.

Seed 0 of each scenario is simulated again and kept in memory
(:func:`gear_hil.analysis.runs.simulated_run`: no recording is written), then drawn by
gear_hil.analysis.figures; the sweep figure is drawn here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from gear_hil.analysis import published as paper
from gear_hil.analysis.figures import FigureFile, GRADE_FIGURES, TIME_FIGURES
from gear_hil.analysis.report import reduction_pct
from gear_hil.analysis.runs import ReportOptions
from gear_hil.analysis.study import PaperStudy, scenario_config, SCENARIOS, SWEEP
from gear_hil.sim.simulate import simulate
import numpy as np

SENSITIVITY_FIGURE = 'sensitivity_d18'
#: Every figure the page embeds (fixed names: a rerun replaces exactly these).
FIGURE_NAMES = tuple(f'{stem}.png' for stem in (
    'fig03_runway_profile', *(f[0] for f in TIME_FIGURES), 'psd_accel',
    *(f[0] for f in GRADE_FIGURES), SENSITIVITY_FIGURE))


def _sweep_reductions(study: PaperStudy, constant: str, key: str):
    d18 = study.scenario('D')
    return [(c.factor, None if c.active is None else
             reduction_pct(d18.passive.get(key), c.active.get(key)))
            for c in study.sensitivity if c.constant == constant]


def write_sensitivity_figure(study: PaperStudy, out_dir: Path,
                             options: ReportOptions) -> FigureFile:
    """Bounce-acceleration reduction against the scale factor of each swept constant."""
    from gear_hil.analysis.figures import save_figure
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.0), dpi=options.dpi, layout='constrained')
    ax = fig.subplots()
    for i, key in enumerate(SWEEP):
        pts = [(f, r) for f, r in _sweep_reductions(study, key, 'bounce_accel') if r is not None]
        f = np.array([p[0] for p in pts])
        mean = np.array([np.mean(p[1]) for p in pts])
        sd = np.array([np.std(p[1], ddof=1) if len(p[1]) > 1 else 0.0 for p in pts])
        ax.errorbar(f, mean, yerr=sd, marker='o', capsize=3, color=f'C{i}',
                    label=SWEEP[key][0])
    ax.axhline(paper.GRADE_D_18_REDUCTION_PCT['bounce_accel'], color='k', ls='--', lw=0.8,
               label='paper (54.87 %)')
    ax.axhline(0.0, color='0.5', lw=0.6)
    ax.set_xscale('log')
    ax.set_xlabel('scale factor on the constant (1 = the values used)')
    ax.set_ylabel('bounce acceleration reduction (%)')
    ax.grid(True, lw=0.3)
    ax.legend(fontsize='small')
    fig.suptitle('Sensitivity of the bounce-acceleration reduction, grade D, 18 m/s')
    path = out_dir / f'{SENSITIVITY_FIGURE}.png'
    save_figure(fig, path, options.dpi)
    return FigureFile(path, None, f'Bounce-acceleration reduction (mean ± sd over '
                      f'{study.seeds} seeds) as each constant is scaled; negative is an '
                      'increase.', 'Sensitivity')


def write_figures(study: PaperStudy, out_dir: Path, options: ReportOptions,
                  tick: Callable[[], None]) -> tuple[FigureFile, ...]:
    """Simulate seed 0 of every scenario (kept in memory) and draw every figure."""
    from gear_hil.analysis.figures import write_grade_figures, write_pair_figures
    from gear_hil.analysis.runs import analysed, simulated_run

    pairs = {}
    for scenario in SCENARIOS:
        recs = []
        for mode in ('passive', 'active'):
            config = scenario_config(study.base, scenario, mode)
            recs.append(analysed(simulated_run(config, simulate(config, keep=True)),
                                 options.settle_s))
            tick()
        pairs[scenario.label] = tuple(recs)
    d18 = pairs.pop(SCENARIOS[0].label)
    figures = (*write_pair_figures(*d18, out_dir, options),
               *write_grade_figures(pairs, out_dir, options),
               write_sensitivity_figure(study, out_dir, options))
    tick()
    return figures

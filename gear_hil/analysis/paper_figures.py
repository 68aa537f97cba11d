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

"""The figures of the paper page: seed 0 of every scenario, the sweep and the valve sizing.

Seed 0 of each scenario is simulated again and kept in memory
(:func:`gear_hil.analysis.runs.simulated_run`: no recording is written), then drawn by
gear_hil.analysis.figures; the sensitivity and valve-sizing figures are drawn here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from gear_hil.analysis import published as paper
from gear_hil.analysis.figures import FigureFile, GRADE_FIGURES, TIME_FIGURES
from gear_hil.analysis.law_study import LAWS, LawStudy, SIZING_FORCES_N, SIZING_SCENARIOS
from gear_hil.analysis.report import reduction_pct
from gear_hil.analysis.runs import ReportOptions
from gear_hil.analysis.study import PaperStudy, scenario_config, SCENARIOS, SWEEP
from gear_hil.sim.simulate import simulate
import numpy as np

SENSITIVITY_FIGURE = 'sensitivity_d18'
#: The laws section's figure: bounce reduction against the force at full travel.
SIZING_FIGURE = 'valve_sizing'
#: The valve-sizing figure's axis stops here (%): a law far below it is in the table.
SIZING_FLOOR_PCT = -60.0
#: Every figure the page embeds (fixed names: a rerun replaces exactly these).
FIGURE_NAMES = tuple(f'{stem}.png' for stem in (
    'fig03_runway_profile', *(f[0] for f in TIME_FIGURES), 'psd_accel',
    *(f[0] for f in GRADE_FIGURES), SENSITIVITY_FIGURE, SIZING_FIGURE))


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


def write_sizing_figure(laws: LawStudy, seeds: int, out_dir: Path,
                        options: ReportOptions) -> FigureFile:
    """Bounce-acceleration reduction against the force at full travel, per law and scenario."""
    from gear_hil.analysis.figures import save_figure
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 4.0), dpi=options.dpi, layout='constrained')
    axes = fig.subplots(1, len(SIZING_SCENARIOS), sharey=True)
    for ax, scenario in zip(axes, SIZING_SCENARIOS):
        for i, law in enumerate(LAWS):
            pts = [p for p in laws.curve(law, scenario.grade) if p.bounce_reduction is not None]
            force = np.array([p.force_n / 1e3 for p in pts])
            mean = np.array([np.mean(p.bounce_reduction) for p in pts])
            sd = np.array([np.std(p.bounce_reduction, ddof=1) if seeds > 1 else 0.0
                           for p in pts])
            ax.errorbar(force, mean, yerr=sd, marker='o', capsize=3, color=f'C{i}', label=law)
        lowest = min((float(np.mean(p.bounce_reduction)) for p in laws.sizing
                      if p.scenario == scenario and p.bounce_reduction is not None),
                     default=0.0)
        if lowest < SIZING_FLOOR_PCT:
            ax.set_ylim(bottom=SIZING_FLOOR_PCT)
        target = float(reduction_pct(*scenario.paper_values['bounce_accel']))
        ax.axhline(target, color='k', ls='--', lw=0.8, label="the paper's PID, as printed")
        ax.annotate(f'paper {target:.1f} %', (SIZING_FORCES_N[0] / 1e3, target),
                    xytext=(0, 3), textcoords='offset points', fontsize='small')
        ax.axvline(laws.base_force_n / 1e3, color='0.5', ls=':', lw=0.8,
                   label='the valve of the runs above')
        ax.axhline(0.0, color='0.5', lw=0.6)
        ax.set_title(scenario.label)
        ax.set_xlabel('force at full spool travel (kN)')
        ax.grid(True, lw=0.3)
    axes[0].set_ylabel('bounce acceleration reduction (%)')
    axes[-1].legend(fontsize='small')
    fig.suptitle('Valve sizing: what each law gets from a stronger valve')
    path = out_dir / f'{SIZING_FIGURE}.png'
    save_figure(fig, path, options.dpi)
    return FigureFile(path, None, f'Bounce-acceleration reduction (mean ± sd over {seeds} '
                      'seeds) against the force at full spool travel, each law designed for '
                      f'its valve; negative is an increase (below {SIZING_FLOOR_PCT:g} % off '
                      'the axis: see the table), a diverged run is left out.',
                      'Valve sizing')


def write_figures(study: PaperStudy, out_dir: Path, options: ReportOptions,
                  tick: Callable[[], None],
                  laws: LawStudy | None = None) -> tuple[FigureFile, ...]:
    """Simulate seed 0 of every scenario (kept in memory) and draw every figure.

    With a laws study, its valve-sizing figure too.
    """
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
    if laws is not None:
        figures += (write_sizing_figure(laws, study.seeds, out_dir, options),)
    tick()
    return figures

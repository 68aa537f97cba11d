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

"""Fixtures of the paper tests: one small run of ``gear-hil paper``, and made-up studies.

The made-up laws studies (FAKE_LAW_CASES) fill the laws section; their pages,
data/results_<case>.md, were written by this code when the section was added and read
through by us; they pin the section's text.

The made-up studies (no simulation) fill every table and phrase of the page; between them
they take every alternative of every phrase. The pages in data/results_<case>.md are what
the page's f-string code wrote for them (before the page became a template, commit 1efbbcb;
results_stiffer.md before its phrases left the code, commit c454be8), with one sentence
corrected since: the one naming the modules that draw the figures.
"""

from pathlib import Path

from gear_control.law import ValveModel
from gear_hil.analysis.figures import FigureFile
from gear_hil.analysis.law_study import (GAIN_FACTORS, LawScenario, LawStudy, RobustCell,
                                         robustness_grid, SIZING_FORCES_N, SIZING_SCENARIOS,
                                         SizingPoint, VALVE_LAGS_S)
from gear_hil.analysis.study import (FACTORS, ModeStats, PaperStudy, ScenarioResult, SCENARIOS,
                                     SensitivityCase, SWEEP)
from gear_hil.base.params import from_mapping
from gear_hil.sim.simulate import SimConfig
import numpy as np
import pytest

KEYS = ('bounce_accel', 'pitch_accel', 'roll_accel', 'bounce_disp', 'pitch_disp', 'roll_disp')
GEAR_NAMES = ('nose', 'left_main', 'right_main')
#: Made-up studies: active RMS scale (above 1 the active gear raises everything), seeds,
#: the sweep settings that diverge and the seed of the made-up numbers; each takes other
#: branches of the discussion ('stiffer': ka ×10 the stiffer-gear trend, and most of the
#: effect left with ki ×0.1).
FAKE_CASES = {
    'raises': {'active_scale': 1.6, 'seeds': 2, 'diverge': (('ka', 10.0), ('ki', 0.1))},
    'lowers': {'active_scale': 0.4, 'seeds': 3, 'diverge': ()},
    'one_seed': {'active_scale': 1.0, 'seeds': 1, 'diverge': (('travel', 0.1),)},
    'stiffer': {'active_scale': 1.1, 'seeds': 3, 'diverge': (), 'seed': 1},
}
#: What the fake pages name: their command, version and folder.
FAKE_COMMAND = 'gear-hil paper --seeds X'
FAKE_VERSION = '0.0.test'
FAKE_PAGE_DIR = Path('/fake/docs')


def _stats(rng, scale, seeds, at_limit):
    rms = {k: scale * rng.uniform(0.5, 1.5, seeds) for k in KEYS}
    rms['strut_travel'] = {g: scale * rng.uniform(0.001, 0.01, seeds) for g in GEAR_NAMES}
    peak = {g: scale * rng.uniform(0.01, 0.05, seeds) for g in GEAR_NAMES}
    share = {g: rng.uniform(0.0, 0.5, seeds) for g in GEAR_NAMES} if at_limit else None
    return rms, peak, share


def fake_study(active_scale, seeds=2, diverge=(), seed=0):
    """Return a study of made-up numbers (no simulation) for every table of the page."""
    rng = np.random.default_rng(seed)
    base = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 0.005, 'duration_s': 2.0,
                                    'settle_s': 1.0})
    results = []
    for scenario in SCENARIOS:
        p = ModeStats(*_stats(rng, 1.0, seeds, False))
        a = ModeStats(*_stats(rng, active_scale, seeds, True))
        results.append(ScenarioResult(scenario, p, a))
    cases = []
    for key in SWEEP:
        for f in FACTORS:
            stats = None if (key, f) in diverge else ModeStats(
                *_stats(rng, active_scale * (1.0 + 0.1 * np.log10(f)), seeds, False))
            cases.append(SensitivityCase(key, f, f'{f * 3:.3g} u', 2e4 * f, stats))
    return PaperStudy(base, seeds, tuple(results), tuple(cases))


#: Made-up laws studies over the 'lowers' study: between them they take every alternative
#: of the laws section's phrases ('unstable': the corner of the robustness grid linearly
#: unstable for the best law, a law diverging at every valve size, and the best law's
#: corner diverged).
FAKE_LAW_CASES = {'laws': {'seed': 2, 'unstable': False},
                  'laws_unstable': {'seed': 3, 'unstable': True},
                  'laws_own_valve': {'seed': 4, 'unstable': None}}


def _ride(rng, scale, seeds, active):
    rms, peak, share = _stats(rng, scale, seeds, active)
    force = {g: (rng.uniform(1e3, 2e4, seeds) if active else np.zeros(seeds))
             for g in GEAR_NAMES}
    return ModeStats(rms, peak, share, wk_bounce_m_per_s2=scale * rng.uniform(0.5, 1.5, seeds),
                     force_rms_n=force, peak_force_n={g: 1.5 * v for g, v in force.items()})


def fake_law_study(study, seed=2, unstable=False):
    """Return a laws study of made-up numbers over ``study``'s passive runs (no simulation).

    ``unstable`` None: the corner of the grid not checked, lqr's smallest valve diverged,
    and the laws' valve model a plant's own (``gear-hil paper --params``).
    """
    rng = np.random.default_rng(seed)
    n = study.seeds
    # The reduction each law gets: the PID raises bounce, the others cut it.
    scales = {'pid': 1.4, 'skyhook': 1.0, 'compensated-skyhook': 0.7, 'lqr': 0.6}
    scenarios = []
    for result in study.scenarios:
        passive = _ride(rng, 1.0, n, False)
        runs = {law: _ride(rng, scale, n, True) for law, scale in scales.items()}
        scenarios.append(LawScenario(result.scenario, passive, runs))
    cells = []
    for law, k, lag, delay in robustness_grid():
        worst = (k, lag, delay) == (max(GAIN_FACTORS), max(VALVE_LAGS_S), 0.0)
        diverged = unstable and worst and law == 'compensated-skyhook'
        verdict = None if unstable is None and worst else not (unstable and worst)
        cells.append(RobustCell(law, k, lag, delay,
                                None if diverged else rng.uniform(-20.0, 40.0, n),
                                verdict, float(rng.uniform(0.99, 1.01))))
    points = []
    for scenario in SIZING_SCENARIOS:
        for law in scales:
            for i, force in enumerate(SIZING_FORCES_N):
                target = {'pid': -10.0 * i, 'skyhook': 5.0 + i,   # never reach the paper
                          'compensated-skyhook': 10.0 * i,       # reaches it on the way
                          'lqr': 60.0 + i}[law]                  # at the smallest valve
                diverged = ((unstable and law == 'skyhook') or (law == 'pid' and i == 7)
                            or (unstable is None and law == 'lqr' and i == 0))
                points.append(SizingPoint(law, scenario, force, None if diverged else
                                          target + rng.uniform(-0.5, 0.5, n)))
    valve = ValveModel(gain_n_per_m2=3.2e10, spool_limit_m=0.0012) if unstable is None else None
    return LawStudy(tuple(scenarios), tuple(cells), tuple(points), 2.0e4, valve)


def fake_figures(page_dir=FAKE_PAGE_DIR):
    """Return two figures the fake pages embed (never drawn)."""
    return [FigureFile(Path(page_dir) / 'figures' / 'fig03_runway_profile.png', 3, 'Runway.'),
            FigureFile(Path(page_dir) / 'figures' / 'psd_accel.png', None, 'PSD.', 'PSD')]


@pytest.fixture
def fake():
    """Return a maker of the made-up studies: called with a key of FAKE_CASES."""
    def make(case):
        return fake_study(**FAKE_CASES[case]), fake_figures()

    return make


@pytest.fixture
def fake_laws():
    """Return a maker of (study, figures, laws study): called with a key of FAKE_LAW_CASES.

    The study is the 'lowers' one; the figures add the valve-sizing figure.
    """
    def make(case):
        study = fake_study(**FAKE_CASES['lowers'])
        figures = [*fake_figures(), FigureFile(FAKE_PAGE_DIR / 'figures' / 'valve_sizing.png',
                                               None, 'Sizing.', 'Valve sizing')]
        return study, figures, fake_law_study(study, **FAKE_LAW_CASES[case])

    return make

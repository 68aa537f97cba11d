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

"""The laws study of the paper page: every built-in law beyond the paper's PID.

Three parts, all on the runways of the paper study (seeds 0..N-1) and against its passive
runs (the valves neutral: a passive run does not depend on the valve):

- every built-in law (:data:`LAWS`, each with its defaults; with a plant valve other than
  the default, each law's valve model is the plant's) on every scenario, with the ride
  (reductions, ISO 2631-1 Wk) and the actuation (strut travel, active force, time at the
  spool limit) of each;
- robustness at grade D, 18 m/s: the plant's valve gain ×0.8, ×1 and ×1.2 against the law's
  own model of it, the valve lag 0, 5 and 10 ms and the transport delay 0, 1 and 2 ms (every
  combination), each with the linearised loop's verdict; ``lqr-lag`` is lqr with the plant's
  valve lag in its design;
- the valve-sizing curve: the force at full travel from 10 to 80 kN (the plant's force gain
  scaled, and each law's valve model with it: a law is designed for the valve it has) at
  grade D, 18 m/s and grade C, 5 m/s.

Pure: numpy and scipy, no rclpy or message packages.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass, replace
from typing import Callable, Mapping

from gear_control.law import ValveModel
from gear_control.laws import LawSetup, load_law
from gear_hil.analysis.report import reduction_pct
from gear_hil.analysis.study import (ModeStats, PaperStudy, run_mode, Scenario, scenario_config,
                                     SCENARIOS)
from gear_hil.sim.simulate import SimConfig
from gear_hil.sim.stability import law_stability
import numpy as np

#: The built-in laws, each with its defaults (config/controllers/<name>.yaml holds the same).
LAWS = ('pid', 'skyhook', 'compensated-skyhook', 'lqr')
#: lqr designed for the plant's valve lag (its ``valve_time_constant_s`` = the plant's).
LAG_AWARE = 'lqr-lag'
#: The laws of the robustness grid.
ROBUST_LAWS = (*LAWS, LAG_AWARE)
#: The plant's valve force gain over the one each law models.
GAIN_FACTORS = (0.8, 1.0, 1.2)
#: The plant's first-order valve lag, s.
VALVE_LAGS_S = (0.0, 0.005, 0.01)
#: The plant's transport delay from command to spool, s (rounded to whole steps).
DELAYS_S = (0.0, 0.001, 0.002)
#: Force at full spool travel of the valve-sizing curve, N.
SIZING_FORCES_N = tuple(1e3 * f for f in range(10, 81, 10))
#: The scenarios of the valve-sizing curve: grade D, 18 m/s and grade C, 5 m/s.
SIZING_SCENARIOS = (SCENARIOS[0], SCENARIOS[2])


def _mapped_models(params, fn: Callable[[ValveModel], ValveModel]):
    changes = {}
    for f in fields(params):
        value = getattr(params, f.name)
        if isinstance(value, ValveModel):
            changes[f.name] = fn(value)
        elif is_dataclass(value) and not isinstance(value, type):
            changes[f.name] = _mapped_models(value, fn)
    return replace(params, **changes) if changes else params


def with_valve_models_scaled(law: LawSetup | None, factor: float) -> LawSetup | None:
    """Return ``law`` with every valve model in its parameters ``factor`` times stronger."""
    if law is None:
        return None
    return LawSetup(law.spec, _mapped_models(
        law.params, lambda v: replace(v, gain_n_per_m2=v.gain_n_per_m2 * factor)))


def plant_valve_model(config: SimConfig) -> ValveModel | None:
    """Return the plant's valve as a law models it; None when the laws' defaults model it.

    The laws' default valve model is the default actuator's (20 kN at 1 mm); a plant with
    another valve (``gear-hil paper --params``) gets laws that model its own.
    """
    act = config.plant.actuator
    valve = ValveModel(gain_n_per_m2=act.force_per_spool_squared_n_per_m2,
                       spool_limit_m=act.spool_limit_m, force_sign=act.force_sign)
    default = ValveModel()
    if (abs(valve.gain_n_per_m2 / default.gain_n_per_m2 - 1.0) < 1e-3
            and (valve.spool_limit_m, valve.force_sign)
            == (default.spool_limit_m, default.force_sign)):
        return None
    return valve


def law_setup(name: str, lag_s: float = 0.0,
              valve: ValveModel | None = None) -> LawSetup | None:
    """Return the built-in law ``name`` with its defaults (None for the PID).

    ``lqr-lag`` is lqr with ``valve_time_constant_s = lag_s``; ``valve`` replaces every
    valve model of the law (None: its defaults).
    """
    if name == 'pid':
        return None
    spec = load_law('lqr' if name == LAG_AWARE else name)
    law = LawSetup(spec, spec.params({'valve_time_constant_s': lag_s}
                                     if name == LAG_AWARE else {}))
    if valve is None:
        return law
    return LawSetup(spec, _mapped_models(law.params, lambda _: valve))


def plant_variant(config: SimConfig, gain_factor: float = 1.0, lag_s: float | None = None,
                  delay_s: float | None = None) -> SimConfig:
    """Return ``config`` with the plant's valve force gain scaled, and its lag and delay set."""
    act = config.plant.actuator
    act = act.replace(force_gain_n_s2_per_m6=act.force_gain_n_s2_per_m6 * gain_factor,
                      valve_time_constant_s=(act.valve_time_constant_s if lag_s is None
                                             else lag_s),
                      transport_delay_s=act.transport_delay_s if delay_s is None else delay_s)
    return config.replace(plant=config.plant.replace(actuator=act))


@dataclass(frozen=True)
class LawScenario:
    """One scenario: the passive runs and each law's (None: the run diverged)."""

    scenario: Scenario
    passive: ModeStats
    laws: Mapping[str, ModeStats | None]

    def reduction(self, law: str, key: str) -> np.ndarray | None:
        """Each seed's reduction of a table key (or ``wk_bounce``) by ``law``, in %."""
        stats = self.laws[law]
        if stats is None:
            return None
        if key == 'wk_bounce':
            return reduction_pct(self.passive.wk_bounce_m_per_s2, stats.wk_bounce_m_per_s2)
        return reduction_pct(self.passive.get(key), stats.get(key))


@dataclass(frozen=True)
class RobustCell:
    """One law at one plant of the robustness grid (grade D, 18 m/s)."""

    law: str
    gain_factor: float
    lag_s: float
    delay_s: float
    #: Per-seed bounce-acceleration reductions, %; None: the run diverged.
    bounce_reduction: np.ndarray | None
    #: The linearised loop: True stable, False unstable, None nothing to check.
    linear_stable: bool | None
    spectral_radius: float | None


@dataclass(frozen=True)
class SizingPoint:
    """One law with one valve size on one scenario."""

    law: str
    scenario: Scenario
    force_n: float
    #: Per-seed bounce-acceleration reductions, %; None: the run diverged.
    bounce_reduction: np.ndarray | None


@dataclass(frozen=True)
class LawStudy:
    """Everything the laws section of the page reports."""

    scenarios: tuple[LawScenario, ...]
    robustness: tuple[RobustCell, ...]
    sizing: tuple[SizingPoint, ...]
    #: The passive runs' force at full travel, N (the default valve's).
    base_force_n: float
    #: The laws' valve model when the plant's valve is not the default (else None).
    valve_model: ValveModel | None = None

    def scenario(self, grade: str) -> LawScenario:
        """Return the laws' results on the scenario of ``grade``."""
        return next(s for s in self.scenarios if s.scenario.grade == grade)

    def cell(self, law: str, gain_factor: float, lag_s: float, delay_s: float) -> RobustCell:
        """Return the robustness cell of ``law`` at that plant."""
        return next(c for c in self.robustness if (c.law, c.gain_factor, c.lag_s, c.delay_s)
                    == (law, gain_factor, lag_s, delay_s))

    def curve(self, law: str, grade: str) -> tuple[SizingPoint, ...]:
        """Return the valve-sizing points of ``law`` on the scenario of ``grade``."""
        return tuple(p for p in self.sizing if p.law == law and p.scenario.grade == grade)


def force_to_reach(points: tuple[SizingPoint, ...], target_pct: float) -> float | None:
    """Return the force at full travel (N) where the mean bounce reduction reaches a target.

    Linear between the first grid point at or above ``target_pct`` and the point before it;
    the first grid point's force if that one already reaches it; None if none does. A
    diverged point is skipped.
    """
    pts = [(p.force_n, float(np.mean(p.bounce_reduction))) for p in points
           if p.bounce_reduction is not None]
    for i, (force, red) in enumerate(pts):
        if red >= target_pct:
            if i == 0:
                return force
            f0, r0 = pts[i - 1]
            return f0 + (target_pct - r0) / (red - r0) * (force - f0)
    return None


def robustness_grid() -> tuple[tuple[str, float, float, float], ...]:
    """Every (law, gain factor, lag, delay) of the robustness grid, in the page's order."""
    return tuple((law, k, lag, delay) for law in ROBUST_LAWS for lag in VALVE_LAGS_S
                 for delay in DELAYS_S for k in GAIN_FACTORS)


def law_study_units() -> int:
    """Return the number of simulated batches of :func:`run_law_study` (its progress total)."""
    return (len(SCENARIOS) * (len(LAWS) - 1) + len(robustness_grid())
            + len(SIZING_SCENARIOS) * len(LAWS) * len(SIZING_FORCES_N))


def _run(config: SimConfig, seeds: int, law: LawSetup | None,
         **options) -> ModeStats | None:
    from gear_sim.errors import UnstableError

    try:
        return run_mode(config, seeds, law=law, **options)
    except UnstableError:
        return None


def _reduction(passive: ModeStats, stats: ModeStats | None) -> np.ndarray | None:
    if stats is None:
        return None
    return reduction_pct(passive.get('bounce_accel'), stats.get('bounce_accel'))


def run_law_study(study: PaperStudy, tick: Callable[[], None] = lambda: None) -> LawStudy:
    """Run the laws study on the runways and passive runs of ``study``.

    ``study`` must have been run with ``ride=True`` (:func:`~gear_hil.analysis.study.run_study`):
    its passive runs are the reference, and its active runs are the PID's.
    ``tick()`` is called after each simulated batch (:func:`law_study_units` in all).
    """
    base, seeds = study.base, study.seeds
    passive = {r.scenario.grade: r.passive for r in study.scenarios}
    if any(p.wk_bounce_m_per_s2 is None for p in passive.values()):
        raise ValueError('the paper study was not run with ride=True')
    valve = plant_valve_model(base)
    scenarios = []
    for result in study.scenarios:
        config = scenario_config(base, result.scenario, 'active')
        runs = {'pid': result.active}
        for name in LAWS[1:]:
            runs[name] = _run(config, seeds, law_setup(name, valve=valve), at_limit=True,
                              ride=True)
            tick()
        scenarios.append(LawScenario(result.scenario, result.passive, runs))
    d18 = scenario_config(base, SCENARIOS[0], 'active')
    cells = []
    for name, k, lag, delay in robustness_grid():
        config = plant_variant(d18, k, lag, delay)
        law = law_setup(name, lag, valve)
        check = law_stability(config.plant, law, config.controller, config.dt_s)
        cells.append(RobustCell(
            name, k, lag, delay, _reduction(passive['D'], _run(config, seeds, law)),
            None if check is None else check.stable,
            None if check is None else float(np.max(check.spectral_radius))))
        tick()
    base_force = base.plant.actuator.max_force_n
    points = []
    for scenario in SIZING_SCENARIOS:
        config = scenario_config(base, scenario, 'active')
        for name in LAWS:
            for force in SIZING_FORCES_N:
                factor = force / base_force
                stats = _run(plant_variant(config, factor), seeds,
                             with_valve_models_scaled(law_setup(name, valve=valve), factor))
                points.append(SizingPoint(name, scenario, force,
                                          _reduction(passive[scenario.grade], stats)))
                tick()
    return LawStudy(tuple(scenarios), tuple(cells), tuple(points), base_force, valve)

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

"""The paper study: every scenario of the paper over N seeds, and the sensitivity sweep.

Runs grade D at 18 m/s and grades B, C and E at 5 m/s, passive and active on the same
runways (seeds 0..N-1), and a sensitivity sweep of the actuator gain and two other decisive
constants at grade D, 18 m/s (:func:`run_study`); the result classes hold the per-seed
statistics the page (gear_hil.analysis.paper_page) reports.

Pure: numpy and scipy, no rclpy or message packages.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, TYPE_CHECKING

from gear_hil.analysis import published as paper
from gear_hil.analysis.report import reduction_pct
from gear_hil.sim.simulate import SimConfig, SimResult, simulate
import numpy as np

if TYPE_CHECKING:
    from gear_control.laws import LawSetup

FACTORS = (0.1, 0.3, 1.0, 3.0, 10.0)


@dataclass(frozen=True)
class Scenario:
    """One scenario of the paper: runway grade and taxi speed."""

    grade: str
    speed_m_per_s: float

    @property
    def label(self) -> str:
        """``grade D, 18 m/s``."""
        return f'grade {self.grade}, {self.speed_m_per_s:g} m/s'

    @property
    def paper_values(self) -> Mapping[str, tuple[float, float]]:
        """The paper's (passive, active) RMS values for this scenario, by table key."""
        if (self.grade, self.speed_m_per_s) == ('D', 18.0):
            return paper.GRADE_D_18
        return paper.SPEED_5.get(self.grade, {}) if self.speed_m_per_s == 5.0 else {}


SCENARIOS = (Scenario('D', 18.0), Scenario('B', 5.0), Scenario('C', 5.0), Scenario('E', 5.0))


@dataclass(frozen=True)
class ModeStats:
    """Per-seed statistics of one mode: the RMS table (arrays of shape (n,)), peak strut."""

    rms: Mapping
    peak_strut_m: Mapping[str, np.ndarray]
    #: Active runs: per gear, the share of steps after settling (0..1) with the valve
    #: command at its limit (the PID clip or the spool travel, whichever is smaller).
    at_limit: Mapping[str, np.ndarray] | None = None
    #: Ride runs (``run_mode(..., ride=True)``): the ISO 2631-1 Wk-weighted RMS of the bounce
    #: acceleration, and per gear the RMS and the largest |Q| of the active force, per seed.
    wk_bounce_m_per_s2: np.ndarray | None = None
    force_rms_n: Mapping[str, np.ndarray] | None = None
    peak_force_n: Mapping[str, np.ndarray] | None = None

    def __post_init__(self) -> None:
        shapes = {np.shape(v) for v in self.peak_strut_m.values()}
        if len(shapes) != 1 or len(next(iter(shapes))) != 1:
            raise ValueError(f'per-seed arrays must share one shape (n,), got {shapes}')

    def get(self, key: str) -> np.ndarray:
        """Per-seed RMS of a table key (``bounce_accel``, ``strut_travel.left_main``)."""
        from gear_hil.analysis.rows import get

        return np.atleast_1d(np.asarray(get(self.rms, key), float))


@dataclass(frozen=True)
class ScenarioResult:
    """Passive and active statistics of one scenario on the same seeds."""

    scenario: Scenario
    passive: ModeStats
    active: ModeStats

    def reduction(self, key: str) -> np.ndarray:
        """Return each seed's reduction of a table key, in %."""
        return reduction_pct(self.passive.get(key), self.active.get(key))


@dataclass(frozen=True)
class SensitivityCase:
    """One point of the sweep: a constant scaled by ``factor`` (active run, or diverged)."""

    constant: str
    factor: float
    value: str
    max_force_n: float
    active: ModeStats | None


@dataclass(frozen=True)
class PaperStudy:
    """Everything the page reports."""

    base: SimConfig  # grade D, 18 m/s, seed 0: the scenarios' common configuration
    seeds: int
    scenarios: tuple[ScenarioResult, ...]
    sensitivity: tuple[SensitivityCase, ...]

    def scenario(self, grade: str) -> ScenarioResult:
        """Return the result of the scenario of ``grade``."""
        return next(r for r in self.scenarios if r.scenario.grade == grade)


def scenario_config(base: SimConfig, scenario: Scenario, mode: str,
                    seed: int = 0) -> SimConfig:
    """Return ``base`` (a SimConfig) on the scenario's runway, in ``mode``, from ``seed``."""
    runway = base.runway.replace(grade=scenario.grade, sigma_m=0.0,
                                 speed_m_per_s=scenario.speed_m_per_s, seed=seed)
    return base.replace(mode=mode, runway=runway)


def wk_bounce_rms(result: SimResult) -> np.ndarray:
    """Per run, the ISO 2631-1 Wk-weighted RMS bounce acceleration after settling (m/s²).

    ``result`` must be kept (``simulate(..., keep=True)``); shape (batch,), or (1,).
    """
    from gear_hil.analysis.iso2631 import comfort, WK

    fs = 1.0 / result.config.dt_s
    accel = np.asarray(result.signals['bounce_accel_m_per_s2']).reshape(
        result.config.n_steps, -1)
    return np.array([comfort(accel[:, i], fs, WK, skip=result.config.settle_steps).rms
                     for i in range(accel.shape[1])])


def run_mode(config: SimConfig, seeds: int, at_limit: bool = False,
             law: LawSetup | None = None, ride: bool = False) -> ModeStats:
    """Simulate ``seeds`` runs (seed .. seed + seeds - 1) of ``config`` together.

    With ``at_limit`` (active runs), the valve commands are kept to measure how often each
    valve sits at its limit after settling. ``law`` replaces the PID of ``config`` (as
    :func:`~gear_hil.sim.simulate.simulate` takes it); its commands are clipped to the spool
    travel, which is then the limit. With ``ride``, the Wk-weighted bounce acceleration and
    the active forces' RMS and peaks are measured too.
    """
    from gear_control.pid import PidLaw
    from gear_hil.base.gears import GEARS
    from gear_sim import OUTPUTS

    res = simulate(config, batch=None if seeds == 1 else seeds, keep=at_limit or ride,
                   law=law)
    peak = np.asarray(res.moments.peak)

    def per_gear(values: np.ndarray, pattern: str) -> dict[str, np.ndarray]:
        return {g: np.atleast_1d(values[..., OUTPUTS.index(pattern.format(g))])
                for g in GEARS}

    share = None
    if at_limit:
        pid = law is None or law.spec.law_class is PidLaw
        controller = config.controller if law is None else law.params
        cmd = np.abs(res.valve_command_m[config.settle_steps:])  # (n, [batch,] 3)
        share = {}
        for i, g in enumerate(GEARS):
            limit = config.plant.actuator.spool_limit_m
            if pid:
                limit = min(getattr(controller, g).output_limit_m, limit)
            share[g] = np.atleast_1d((cmd[..., i] >= limit * (1.0 - 1e-12)).mean(axis=0))
    extra = {}
    if ride:
        extra = {'wk_bounce_m_per_s2': wk_bounce_rms(res),
                 'force_rms_n': per_gear(np.asarray(res.moments.rms), '{}_active_force_n'),
                 'peak_force_n': per_gear(peak, '{}_active_force_n')}
    return ModeStats(res.rms(reduce=None), per_gear(peak, '{}_strut_m'), share, **extra)


def _scale_gain(config: SimConfig, f: float) -> SimConfig:
    act = config.plant.actuator
    return config.replace(plant=config.plant.replace(
        actuator=act.replace(force_gain_n_s2_per_m6=act.force_gain_n_s2_per_m6 * f)))


def _scale_travel(config: SimConfig, f: float) -> SimConfig:
    act = config.plant.actuator
    ctl = config.controller
    per = {g: getattr(ctl, g).replace(output_limit_m=getattr(ctl, g).output_limit_m * f)
           for g in ('nose', 'left_main', 'right_main')}
    return config.replace(
        plant=config.plant.replace(actuator=act.replace(spool_limit_m=act.spool_limit_m * f)),
        controller=ctl.replace(**per))


def _scale_ki(config: SimConfig, f: float) -> SimConfig:
    ctl = config.controller
    per = {g: getattr(ctl, g).replace(gains=getattr(ctl, g).gains.replace(
        ki_per_s=getattr(ctl, g).gains.ki_per_s * f)) for g in ('left_main', 'right_main')}
    return config.replace(controller=ctl.replace(**per))


#: The swept constants: key -> (name on the page, how to scale a config, value shown).
SWEEP: Mapping[str, tuple[str, Callable, Callable]] = {
    'ka': ('valve force gain ka', _scale_gain,
           lambda c: f'{c.plant.actuator.force_gain_n_s2_per_m6:.3g} N s²/m⁶'),
    'travel': ('spool travel limit (valve and PID clip)', _scale_travel,
               lambda c: f'{c.plant.actuator.spool_limit_m * 1e3:.3g} mm'),
    'ki': ('main-gear integral gain ki', _scale_ki,
           lambda c: f'{c.controller.left_main.gains.ki_per_s:.3g} 1/s'),
}


def run_study(base: SimConfig, seeds: int, progress: Callable[[int, int], None] | None = None,
              extra_units: int = 0, ride: bool = False) -> PaperStudy:
    """Every scenario passive and active, then the sweep at grade D, 18 m/s.

    ``progress(done, total)`` is called after each simulated batch; ``total`` counts
    ``extra_units`` more (the caller's figure work). With ``ride`` the scenarios' runs
    measure the ride and the forces too (:func:`run_mode`), as the laws study needs.
    """
    from gear_sim.errors import UnstableError

    total = 2 * len(SCENARIOS) + len(SWEEP) * (len(FACTORS) - 1) + extra_units
    done = 0

    def tick() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    results = []
    for scenario in SCENARIOS:
        stats = {}
        for mode in ('passive', 'active'):
            stats[mode] = run_mode(scenario_config(base, scenario, mode), seeds,
                                   at_limit=mode == 'active', ride=ride)
            tick()
        results.append(ScenarioResult(scenario, stats['passive'], stats['active']))
    d18 = results[0]
    active = scenario_config(base, SCENARIOS[0], 'active')
    cases = []
    for key, (_, scale, _show) in SWEEP.items():
        for f in FACTORS:
            config = scale(active, f)
            if f == 1.0:
                stats = d18.active
            else:
                try:
                    stats = run_mode(config, seeds)
                except UnstableError:
                    stats = None
                tick()
            cases.append(SensitivityCase(key, f, _show(config),
                                         config.plant.actuator.max_force_n, stats))
    return PaperStudy(base, seeds, tuple(results), tuple(cases))

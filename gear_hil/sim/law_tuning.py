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


"""Tuning a control law's gains on the batched offline simulator (``gear-hil tune --controller``).

The search (scipy.optimize.minimize, Nelder-Mead within bounds) moves the law's tunable gains,
shared by the three gears, to minimise an objective over several seeds at once: every
evaluation runs the same runways (common random numbers), so two candidates differ only by
their gains. A candidate is admissible only if its linearised closed loop
(:func:`gear_hil.sim.stability.law_stability`) is stable with the plant's valve as
modelled and ``valve_gain_margin`` stronger and weaker: the robustness margin. An
inadmissible candidate, or one whose run diverges, scores a penalty above any admissible
one. The valve limit holds by construction: every command is clipped to the spool travel.

A law names its tunable gains and their bounds in a ``TUNABLE`` class attribute
(``{'damping_fraction': (0.0, 0.95), ...}``, dotted names for nested parameters).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Callable, Mapping

from gear_control.errors import LawError
from gear_control.laws import gear_sections, LawSetup, LawSpec, merged
from gear_hil.base.gears import GEARS
from gear_hil.base.params import describe_values, nested
from gear_hil.sim.simulate import SimConfig, SimResult, simulate
from gear_hil.sim.stability import law_stability
from gear_sim.errors import UnstableError
import numpy as np
from scipy.optimize import minimize
import yaml

#: Score of a candidate that is unstable or diverges (an admissible one scores about 1).
PENALTY = 1.0e3


def bounce_ratio(passive: SimResult, active: SimResult) -> float:
    """Mean over seeds of active / passive RMS bounce acceleration (1: no change)."""
    return float(np.mean(active.rms_of('bounce_accel_m_per_s2')
                         / passive.rms_of('bounce_accel_m_per_s2')))


def balanced_ratio(passive: SimResult, active: SimResult) -> float:
    """Mean over seeds and over bounce, pitch and roll of the active / passive RMS ratio."""
    names = ('bounce_accel_m_per_s2', 'pitch_accel_rad_per_s2', 'roll_accel_rad_per_s2')
    return float(np.mean([active.rms_of(n) / passive.rms_of(n) for n in names]))


#: Objectives computed from the RMS statistics (the CLI adds ``wk``, which needs signals).
OBJECTIVES: dict[str, Callable[[SimResult, SimResult], float]] = {
    'bounce': bounce_ratio, 'balanced': balanced_ratio}


def tunable(spec: LawSpec) -> dict[str, tuple[float, float]]:
    """Return the law's tunable gains and bounds; LawError if they are not sound.

    Each name must be a float parameter of the law (dotted for a nested one) and its
    bounds finite, low < high and within the parameter's own range.
    """
    gains = getattr(spec.law_class, 'TUNABLE', None)
    if not gains:
        raise LawError(f'controller {spec.name!r} declares no TUNABLE gains to search '
                       "(a class attribute {'name': (low, high), ...})")
    rows = {row['name']: row for row in describe_values(_one_set(spec, spec.params()))}
    for name, bounds in gains.items():
        row = rows.get(name)
        if row is None or row['type'] != 'float':
            raise LawError(f'controller {spec.name!r}: TUNABLE {name!r} is not a float '
                           f'parameter of the law (its parameters: {", ".join(rows)})')
        low, high = bounds
        lo, hi = row.get('min'), row.get('max')
        if not (math.isfinite(low) and math.isfinite(high) and low < high) or \
                (lo is not None and low < lo) or (hi is not None and high > hi):
            raise LawError(f'controller {spec.name!r}: TUNABLE {name} bounds {bounds!r} are '
                           "not finite low < high within the parameter's range")
    return dict(gains)


def _one_set(spec: LawSpec, params):
    """Return the set the gains are read from: the left main gear's, or the only one."""
    return params if spec.centralised else params.left_main


def rounded(value: float, digits: int = 6) -> float:
    """Return ``value`` to ``digits`` significant digits (the printed tuned gains)."""
    return float(f'{value:.{digits}g}')


@dataclass(frozen=True)
class TuneResult:
    """The search's outcome: gains and objective at the start and at the best point."""

    law: str
    objective: str
    seeds: int
    start: dict[str, float]
    best: dict[str, float]
    start_value: float
    best_value: float
    evaluations: int
    setup: LawSetup

    @property
    def stable(self) -> bool:
        """Whether the best point is admissible (stable within the margin)."""
        return self.best_value < PENALTY

    def yaml_block(self) -> str:
        """Return the ``--controller-params`` file of the best point: every parameter.

        Each gear's parameters as given, of every type, the tuned gains to 6 significant
        digits; doubles are written as PyYAML writes them, with a decimal point.
        """
        tuned = nested({name: rounded(value) for name, value in self.best.items()})
        if self.setup.spec.centralised:
            data = merged(self.setup.params.to_dict(), tuned)
        else:
            data = {gear: merged(section, tuned)
                    for gear, section in self.setup.params.to_dict().items()}
        return yaml.safe_dump(data, sort_keys=False)


def tune_law(config: SimConfig, spec: LawSpec, base: Mapping[str, Any] | None = None,
             objective: str = 'bounce', seeds: int = 4, max_evaluations: int = 60,
             valve_gain_margin: float = 0.2,
             score: Callable[[SimResult, SimResult], float] | None = None, keep: bool = False,
             progress: Callable[[int, int], None] | None = None) -> TuneResult:
    """Search the law's TUNABLE gains; ``base`` holds its other parameters (per gear).

    ``score`` replaces :data:`OBJECTIVES` [``objective``] (the CLI's Wk objective, with
    ``keep`` for the signals it needs). The gains are shared by the three gears: the start
    is the left main gear's gains of ``base`` (or the law's defaults) on all three, clipped
    to the bounds. A centralised law has one set of parameters, ``base`` and the gains
    alike. At most ``max_evaluations`` runs (a point met again is not run again).
    """
    if seeds < 1 or max_evaluations < 1:
        raise ValueError('seeds and max_evaluations must be >= 1')
    if not 0.0 <= valve_gain_margin < 1.0:
        raise ValueError(f'valve_gain_margin must be in [0, 1), got {valve_gain_margin!r}')
    score = score or OBJECTIVES[objective]
    gains = tunable(spec)
    names = list(gains)
    low = np.array([gains[n][0] for n in names])
    span = np.array([gains[n][1] for n in names]) - low
    given = {r['name']: r['default'] for r in
             describe_values(_one_set(spec, spec.params(base)))}
    start = {n: min(max(float(given[n]), gains[n][0]), gains[n][1]) for n in names}
    active_cfg = config.replace(mode='active')
    try:
        passive = simulate(config.replace(mode='passive'), batch=seeds, keep=keep)
    except UnstableError as exc:
        raise LawError(f'the passive aircraft diverged on these runways: {exc}') from None
    act = config.plant.actuator
    plants = [config.plant] + [config.plant.replace(actuator=act.replace(
        force_gain_n_s2_per_m6=act.force_gain_n_s2_per_m6 * f))
        for f in (1.0 - valve_gain_margin, 1.0 + valve_gain_margin) if valve_gain_margin]
    evaluations = [0]

    sections = {} if spec.centralised else gear_sections(base)

    def setup_of(values: Mapping[str, float]) -> LawSetup:
        # The candidate's gains on top of every gear's own parameters (or the one set).
        tuned = nested({k: float(v) for k, v in values.items()})
        if spec.centralised:
            return LawSetup(spec, spec.params(merged(dict(base or {}), tuned)))
        return LawSetup(spec, spec.params({g: merged(sections.get(g, {}), tuned)
                                           for g in GEARS}))

    def evaluate(values: Mapping[str, float]) -> float:
        evaluations[0] += 1
        if progress is not None:
            progress(min(evaluations[0], max_evaluations), max_evaluations)
        setup = setup_of(values)
        loops = [law_stability(p, setup, config.controller, config.dt_s) for p in plants]
        if any(loop is None for loop in loops):
            raise LawError(f'controller {spec.name!r} has no linear_state_space(): its '
                           'stability cannot be checked, so it cannot be tuned here')
        worst = max(float(loop.spectral_radius.max()) for loop in loops)
        if worst >= 1.0:
            return PENALTY + worst
        try:
            return score(passive, simulate(active_cfg, batch=seeds, keep=keep, law=setup))
        except UnstableError:
            return 2.0 * PENALTY

    seen: dict[tuple[float, ...], float] = {}

    def cost(u: np.ndarray) -> float:
        key = tuple(np.clip(u, 0.0, 1.0))
        if key not in seen:  # Nelder-Mead revisits its start: one run for it
            seen[key] = evaluate(dict(zip(names, low + span * np.array(key))))
        return seen[key]

    u0 = (np.array([start[n] for n in names]) - low) / span
    start_value = cost(u0)
    # Nelder-Mead from a simplex a quarter of each range wide (towards the middle of the
    # range): its first steps are large, so a small budget still explores.
    simplex = [u0] + [u0 + np.eye(len(names))[i] * (0.25 if u0[i] < 0.5 else -0.25)
                      for i in range(len(names))]
    found = minimize(cost, u0, method='Nelder-Mead', bounds=[(0.0, 1.0)] * len(names),
                     options={'maxfev': max_evaluations, 'initial_simplex': simplex,
                              'xatol': 1e-3, 'fatol': 1e-4})
    u_best = np.clip(found.x, 0.0, 1.0)
    best_value = float(found.fun)
    if best_value > start_value:  # never hand back worse than the start
        u_best, best_value = u0, start_value
    best = {n: float(v) for n, v in zip(names, low + span * u_best)}
    return TuneResult(spec.name, objective, seeds, start, best, start_value, best_value,
                      evaluations[0], setup_of(best))

"""Real-time timing telemetry (pure): step-period jitter, command age, late steps."""

from __future__ import annotations

import numpy as np


class TimingTelemetry:
    """Collect step periods (s) and command ages (steps) of a real-time run.

    A step is *late* when its period exceeds 1.5 nominal periods; the whole periods beyond
    the first in such a gap count as *missed* steps. A stepper on absolute deadlines runs
    missed steps late, back to back, and counts them in ``overrun_steps`` as well.
    """

    def __init__(self, dt_s: float):
        self.dt_s = dt_s
        self.periods: list[float] = []
        self.ages: list[int] = []
        self.stale_runway = 0
        self.overrun_steps = 0

    def add_period(self, period_s: float) -> None:
        """Record the wall time between two successive steps."""
        self.periods.append(period_s)

    def add_command_age(self, age_steps: int) -> None:
        """Record how many steps old the newest valve command was when applied."""
        self.ages.append(int(age_steps))

    def summary(self) -> dict[str, float]:
        """Jitter percentiles (s), late and missed counts, command age percentiles."""
        p = np.asarray(self.periods)
        a = np.asarray(self.ages) if self.ages else np.zeros(1)
        out = {'steps': float(len(p) + 1 if len(p) else 0), 'late_steps': 0.0,
               'missed_steps': 0.0, 'late_fraction': 0.0,
               'command_age_p50_steps': float(np.percentile(a, 50)),
               'command_age_p99_steps': float(np.percentile(a, 99)),
               'command_age_max_steps': float(a.max()),
               'stale_runway_steps': float(self.stale_runway),
               'overrun_steps': float(self.overrun_steps)}
        if len(p):
            jitter = np.abs(p - self.dt_s)
            late = p > 1.5 * self.dt_s
            out.update({'period_mean_s': float(p.mean()),
                        'jitter_p50_s': float(np.percentile(jitter, 50)),
                        'jitter_p99_s': float(np.percentile(jitter, 99)),
                        'jitter_max_s': float(jitter.max()),
                        'late_steps': float(late.sum()),
                        'missed_steps': float(
                            np.maximum(np.floor(p / self.dt_s) - 1, 0)[late].sum()),
                        'late_fraction': float(late.mean())})
        return out

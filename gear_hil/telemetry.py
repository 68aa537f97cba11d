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
        self._last_tick_s: float | None = None

    def tick(self, now_s: float) -> None:
        """Record a step started at ``now_s`` (s): the period since the previous one."""
        if self._last_tick_s is not None:
            self.add_period(now_s - self._last_tick_s)
        self._last_tick_s = now_s

    def add_period(self, period_s: float) -> None:
        """Record the wall time between two successive steps."""
        self.periods.append(period_s)

    def add_inputs(self, command_age_steps: int, runway_held: bool) -> None:
        """Record a step's command age (steps) and whether its runway sample was held."""
        self.add_command_age(command_age_steps)
        self.stale_runway += bool(runway_held)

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


def finish_message(steps: int, wall_s: float, round_trip_s=None) -> str:
    """Return the plant's last log line: steps, wall time, (lockstep) round-trip times."""
    if round_trip_s is None:
        return f'finished {steps} steps in {wall_s:.3f} s (real time)'
    rt = np.percentile(round_trip_s, [50, 99]) * 1e6 if len(round_trip_s) else [0.0, 0.0]
    return (f'finished {steps} steps in {wall_s:.3f} s ({steps / wall_s:.0f} steps/s; '
            f'round trip p50 {rt[0]:.0f} us, p99 {rt[1]:.0f} us)')

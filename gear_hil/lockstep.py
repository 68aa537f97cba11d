"""Lockstep bookkeeping (pure): which inputs of step k have arrived.

The plant advances step k only when it holds the runway excitation and every gear's valve
command for t_k. Messages may arrive in any order and ahead of time; duplicates and stale
messages are counted and ignored.
"""

from __future__ import annotations

import numpy as np


class StepGate:
    """Inputs of each step, keyed by step index."""

    def __init__(self, n_gears: int = 3):
        self.n_gears = n_gears
        self._runway: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._commands: dict[int, dict[int, float]] = {}
        self.next_step = 0
        self.duplicates = 0
        self.stale = 0

    def _fresh(self, k: int) -> bool:
        if k < self.next_step:
            self.stale += 1
            return False
        return True

    def add_runway(self, k: int, elevation_m, rate_m_per_s) -> None:
        """Record the runway sample of step k."""
        if not self._fresh(k):
            return
        if k in self._runway:
            self.duplicates += 1
            return
        self._runway[k] = (np.asarray(elevation_m, float), np.asarray(rate_m_per_s, float))

    def add_command(self, gear_index: int, k: int, spool_m: float) -> None:
        """Record gear ``gear_index``'s valve command for step k."""
        if not self._fresh(k):
            return
        cmds = self._commands.setdefault(k, {})
        if gear_index in cmds:
            self.duplicates += 1
            return
        cmds[gear_index] = float(spool_m)

    def ready(self) -> bool:
        """Return True when every input of :attr:`next_step` is here."""
        k = self.next_step
        return k in self._runway and len(self._commands.get(k, ())) == self.n_gears

    def missing(self) -> list[str]:
        """Names of what :attr:`next_step` still waits for."""
        k = self.next_step
        out = [] if k in self._runway else ['runway']
        have = self._commands.get(k, {})
        return out + [f'command {i}' for i in range(self.n_gears) if i not in have]

    def take(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pop the inputs of :attr:`next_step` (elevation, rate, commands) and move on."""
        if not self.ready():
            raise RuntimeError(f'step {self.next_step} is not ready: waits for '
                               f'{", ".join(self.missing())}')
        k = self.next_step
        elevation, rate = self._runway.pop(k)
        cmds = self._commands.pop(k)
        self.next_step += 1
        return elevation, rate, np.array([cmds[i] for i in range(self.n_gears)])

    def pop_runway(self, k: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Real time: pop step k's runway sample (None if it has not arrived), drop older."""
        for old in [j for j in self._runway if j < k]:
            del self._runway[old]
        self.next_step = k + 1
        return self._runway.pop(k, None)

"""Simulation time: step k is stamped t_k = round(k dt) in integer nanoseconds (pure)."""

from __future__ import annotations

__all__ = ['step_of', 'step_time_ns']


def step_time_ns(k: int, dt_s: float) -> int:
    """Stamp of step k: round(k dt) in nanoseconds (exact for dt a whole number of ns)."""
    return int(round(k * dt_s * 1e9))


def step_of(t_ns: int, dt_s: float) -> int:
    """Step index of a stamp: the inverse of :func:`step_time_ns`."""
    return int(round(t_ns / (dt_s * 1e9)))

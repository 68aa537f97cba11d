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

"""Absolute step deadlines for real-time stepping, and the thread that keeps them.

:class:`Deadlines` is pure (the caller supplies the time); :class:`SteppingThread` reads
the clock it is given, by default ``time.perf_counter``.

Step k is due at ``start_s + k * period_s``. Deadlines never drift: a step that runs late
does not push the ones after it back. A stepper that falls a whole period or more behind
catches up by running the overdue steps back to back, so simulated time keeps pace with
the wall clock; each step started a whole period or more after its deadline is counted
as *overrun*.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Callable


class Deadlines:
    """The deadline of each step of a fixed-rate loop.

    Parameters
    ----------
    period_s : float
        Step period, s (> 0).
    start_s : float
        Time of step 0 on the caller's clock, s.
    """

    def __init__(self, period_s: float, start_s: float):
        if not (math.isfinite(period_s) and period_s > 0):
            raise ValueError(f'period_s must be finite and > 0, got {period_s!r}')
        if not math.isfinite(start_s):
            raise ValueError(f'start_s must be finite, got {start_s!r}')
        self.period_s = float(period_s)
        self.start_s = float(start_s)
        self.step = 0
        self.overrun_steps = 0

    def due_s(self) -> float:
        """Deadline of the next step, s."""
        return self.start_s + self.step * self.period_s

    def wait_s(self, now_s: float) -> float:
        """Time to wait before the next step is due (0 when it is due or overdue), s."""
        return max(0.0, self.due_s() - now_s)

    def advance(self, now_s: float) -> int:
        """Mark the next step as started at ``now_s``; return how many periods it is late.

        0 means on time (started less than one period after its deadline).
        """
        behind = int((now_s - self.due_s()) // self.period_s) if now_s > self.due_s() else 0
        self.overrun_steps += behind > 0
        self.step += 1
        return behind


class SteppingThread(threading.Thread):
    """Call ``tick()`` at each deadline of ``period_s`` until ``finished()`` or :meth:`stop`.

    The real-time loop of plant_node, kept out of the node shell. ``deadlines`` counts the
    steps run a period or more late (``overrun_steps``). An exception in ``tick`` ends the
    loop and is handed to ``on_error``. The loop waits on its stop event, so
    :meth:`request_stop` wakes it at once. ``on_start`` runs first, in the thread (e.g. to
    raise the thread's own priority). ``clock`` defaults to the monotonic
    ``time.perf_counter``; ``sleep`` (tests) replaces the wait.
    """

    def __init__(self, period_s: float, tick: Callable[[], None],
                 finished: Callable[[], bool], on_error: Callable[[BaseException], None], *,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], object] | None = None, name: str = 'stepping',
                 on_start: Callable[[], None] | None = None):
        super().__init__(name=name, daemon=True)
        self._on_start = on_start
        self.deadlines = Deadlines(period_s, clock() + period_s)
        self._tick, self._finished, self._on_error = tick, finished, on_error
        self._stop_event = threading.Event()
        self._clock, self._sleep = clock, sleep or self._stop_event.wait

    def run(self) -> None:
        """Step until finished or stopped."""
        try:
            if self._on_start is not None:
                self._on_start()
            while not self._stop_event.is_set() and not self._finished():
                wait = self.deadlines.wait_s(self._clock())
                if wait > 0.0:
                    self._sleep(wait)
                    if self._stop_event.is_set():
                        break
                self.deadlines.advance(self._clock())
                self._tick()
        except Exception as exc:  # noqa: BLE001 - handed to the owner, who reports it
            self._on_error(exc)

    def request_stop(self) -> None:
        """Ask the loop to end after the current step (safe from any thread)."""
        self._stop_event.set()

    def stop(self, timeout_s: float = 5.0) -> bool:
        """Ask the loop to end and wait for it; return whether it has ended."""
        self.request_stop()
        if self.is_alive() and self is not threading.current_thread():
            self.join(timeout_s)
        return not self.is_alive()

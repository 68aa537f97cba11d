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

"""A minimal progress bar on stderr for long runs (CLI layer: it reads the wall clock)."""

from __future__ import annotations

import sys
import time
from typing import Callable, TextIO


class ProgressBar:
    """Draw ``label [#####.....] 42% ETA 3 s`` on a terminal once work takes long.

    Nothing is drawn until ``delay_s`` has passed, so short runs stay quiet, nor when
    ``stream`` is not a terminal (logs are not flooded with carriage returns).
    Call the instance as ``bar(done, total)``; :meth:`close` ends the line.
    """

    def __init__(self, label: str, stream: TextIO | None = None, delay_s: float = 2.0,
                 clock: Callable[[], float] = time.monotonic, width: int = 30):
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.delay_s = delay_s
        self.clock = clock
        self.width = width
        self.start = clock()
        self.drawn = False
        self.enabled = bool(getattr(self.stream, 'isatty', lambda: False)())

    def __call__(self, done: int, total: int) -> None:
        """Report progress: ``done`` of ``total`` units."""
        elapsed = self.clock() - self.start
        if not self.enabled or elapsed < self.delay_s or total <= 0:
            return
        frac = min(max(done / total, 0.0), 1.0)
        fill = int(round(frac * self.width))
        eta = elapsed * (1.0 - frac) / frac if frac > 0 else float('inf')
        self.stream.write(f'\r{self.label} [{"#" * fill}{"." * (self.width - fill)}] '
                          f'{100 * frac:3.0f}% ETA {eta:4.0f} s')
        self.stream.flush()
        self.drawn = True

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Finish the bar's line, if one was drawn."""
        if self.drawn:
            self.stream.write('\n')
            self.stream.flush()
            self.drawn = False


def progress_bar(label: str, quiet: bool):
    """Return a context manager giving a :class:`ProgressBar`, or None when ``quiet``."""
    import contextlib

    return contextlib.nullcontext() if quiet else ProgressBar(label)

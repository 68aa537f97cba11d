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

"""What every runway source returns: ``RunwayBlock``, and the ``RunwaySource`` protocol."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from gear_hil.base.errors import ParameterError
import numpy as np
from numpy.typing import NDArray

#: Order of the last axis of every runway array.


@dataclass(frozen=True, eq=False)
class RunwayBlock:
    """A block of runway input, time-major, the last axis in :data:`GEARS` order.

    Attributes
    ----------
    elevation_m : numpy.ndarray
        Runway elevation under each tyre at t_k, shape (n_steps, 3) or (n_steps, batch, 3).
    rate_m_per_s : numpy.ndarray
        (z[k+1] - z[k]) / dt: the mean slope over the hold interval [t_k, t_k + dt),
        same shape. Holding it over the step carries the elevation exactly from z[k]
        to z[k+1].
    start_step : int
        Index k of the first row; t_k = k * dt_s.
    dt_s : float
        Sample time, s.

    Both arrays are read-only.

    """

    elevation_m: NDArray[np.float64]
    rate_m_per_s: NDArray[np.float64]
    start_step: int
    dt_s: float

    def __post_init__(self) -> None:
        """Make the arrays read-only."""
        self.elevation_m.setflags(write=False)
        self.rate_m_per_s.setflags(write=False)

    @property
    def n_steps(self) -> int:
        """Number of rows."""
        return int(self.elevation_m.shape[0])

    @property
    def t0_s(self) -> float:
        """Time of the first row, s."""
        return self.start_step * self.dt_s

    @property
    def time_s(self) -> NDArray[np.float64]:
        """Time of every row, (start_step + i) * dt_s, shape (n_steps,)."""
        return (self.start_step + np.arange(self.n_steps)) * self.dt_s


@runtime_checkable
class RunwaySource(Protocol):
    """A runway that is read in consecutive blocks.

    Successive :meth:`generate` calls continue the same stream: one call for n steps and
    any split of n into chunks give bit-identical arrays.
    """

    @property
    def dt_s(self) -> float:
        """Sample time, s."""
        ...

    @property
    def steps_generated(self) -> int:
        """Number of steps already returned (the start step of the next block)."""
        ...

    def generate(self, n_steps: int) -> RunwayBlock:
        """Return the next ``n_steps`` samples."""
        ...


def check_n_steps(n_steps: int) -> int:
    """Validate a block length; return it as an int."""
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)):
        raise ParameterError('n_steps', f'expected an integer, got {n_steps!r}')
    if n_steps < 0:
        raise ParameterError('n_steps', f'must be >= 0, got {n_steps!r}')
    return int(n_steps)


def check_positive(name: str, value: float) -> float:
    """Validate a finite, strictly positive scalar argument; return it as a float."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(name, f'expected a number, got {value!r}')
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise ParameterError(name, f'must be finite and > 0, got {value!r}')
    return value

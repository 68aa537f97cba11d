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

"""Running statistics over named signals (pure numpy)."""

from __future__ import annotations

import numpy as np


class RunningMoments:
    """Accumulate count, sum, sum of squares and peak |value| along the time axis.

    ``add(values)`` takes an array (n_steps, ..., n_signals); statistics keep the
    trailing shape (..., n_signals), so a batch of runs is summarised per run.
    """

    def __init__(self) -> None:
        self.count = 0
        self.sum: np.ndarray | float = 0.0
        self.sumsq: np.ndarray | float = 0.0
        self.peak: np.ndarray | float = 0.0

    def add(self, values: np.ndarray) -> None:
        """Fold a block of samples (time on axis 0) into the statistics."""
        if values.shape[0] == 0:
            return
        self.count += values.shape[0]
        self.sum = self.sum + values.sum(axis=0)
        self.sumsq = self.sumsq + np.einsum('i...,i...->...', values, values)
        self.peak = np.maximum(self.peak, np.abs(values).max(axis=0))

    @property
    def mean(self) -> np.ndarray:
        """Mean over time."""
        return np.asarray(self.sum) / self.count

    @property
    def mean_square(self) -> np.ndarray:
        """Mean of the squares over time."""
        return np.asarray(self.sumsq) / self.count

    @property
    def rms(self) -> np.ndarray:
        """Root mean square about zero (static equilibrium), the paper's statistic."""
        return np.sqrt(self.mean_square)

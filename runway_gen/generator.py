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

"""Random runway: three correlated exact OU tracks, generated block by block.

Track layout (gear order [nose, left_main, right_main]), with gamma = ``coherence`` and
u0, um, uL, uR four independent stationary unit OU processes of the same alpha V::

    nose       = sigma u0(t)
    left_main  = sigma (sqrt(gamma) m(t) + sqrt(1 - gamma) uL(t))
    right_main = sigma (sqrt(gamma) m(t) + sqrt(1 - gamma) uR(t))

so every track is an exact OU process of standard deviation sigma and corr(L, R) = gamma
at every lag. The shared main component m is

* ``tracks='independent'``: m = um, independent of the nose;
* ``tracks='delayed'``: m(t) = u0(t - D), the profile the nose met, with D = (a + b) / V
  quantised to ``delay_steps`` = round(D / dt) whole steps (halves round up). u0 is started
  ``delay_steps`` samples before t = 0, so all tracks are stationary from t = 0. With
  gamma = 1 both mains are exactly the nose track delayed by ``delay_steps``.

Seeding: a single run (``batch=None``) draws from ``numpy.random.default_rng(seed)``;
batch member i draws from ``default_rng(seed + i)``, so member i is bit-identical to the
single run with ``seed + i``. Each step consumes one row of four standard normals
(u0, um, uL, uR), the first row being the stationary initial state; both layouts consume
the same stream (um is drawn but unused in the delayed layout).
"""

from __future__ import annotations

from gear_hil.base.errors import ParameterError
import numpy as np
from runway_gen.base import check_n_steps, check_positive, RunwayBlock
from runway_gen.params import RunwayParams
from runway_gen.shaping import ou_coefficients, ou_propagate

_N_UNIT = 4  # unit processes per run: u0 (nose), um (shared main), uL, uR


def quantise_delay(delay_s: float, dt_s: float) -> int:
    """Return the delay in whole steps, nearest to ``delay_s / dt_s``, halves rounded up."""
    return int(np.floor(delay_s / dt_s + 0.5))


class RunwayGenerator:
    """Random runway source following the shaping filter of eqs. 23-24.

    Parameters
    ----------
    params : RunwayParams
        Grade, speed, track layout, coherence and seed.
    dt_s : float
        Sample time, s (the variance is sigma^2 at any dt).
    wheelbase_m : float
        a + b, CG-to-nose plus CG-to-main-axle distance, m (used by ``tracks='delayed'``).
    batch : int or None
        None for one run (arrays (n, 3)); an int >= 1 for that many independent runs
        (arrays (n, batch, 3)), member i seeded with ``params.seed + i``.

    Notes
    -----
    ``generate`` returns elevation z[k] and rate (z[k+1] - z[k]) / dt, so the generator
    keeps one sample of lookahead (plus ``delay_steps`` in the delayed layout). Successive
    calls continue the same stream: any chunking gives bit-identical arrays.

    """

    def __init__(self, params: RunwayParams, dt_s: float, wheelbase_m: float,
                 batch: int | None = None):
        if not isinstance(params, RunwayParams):
            raise ParameterError('params', f'expected RunwayParams, got {type(params).__name__}')
        if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int)
                                  or batch < 1):
            raise ParameterError('batch', f'must be None or an integer >= 1, got {batch!r}')
        self._params = params
        self._dt_s = check_positive('dt_s', dt_s)
        self._wheelbase_m = check_positive('wheelbase_m', wheelbase_m)
        self._batch = batch
        self._sigma_m = params.effective_sigma_m
        self._phi, self._gain = ou_coefficients(params.alpha_rad_per_m, params.speed_m_per_s,
                                                self._dt_s)
        self._w_shared, self._w_own = params.coherence_weights
        if params.tracks == 'delayed':
            self._delay_steps = quantise_delay(self._wheelbase_m / params.speed_m_per_s,
                                               self._dt_s)
        else:
            self._delay_steps = 0
        n_members = 1 if batch is None else batch
        self._rngs = [np.random.default_rng(params.seed + i) for i in range(n_members)]
        # Unit samples of indices [self._k, self._k + len(self._buf)), shape (L, members, 4).
        self._buf = np.empty((0, n_members, _N_UNIT))
        self._n_drawn = 0
        self._k = 0

    @property
    def params(self) -> RunwayParams:
        """The parameters."""
        return self._params

    @property
    def dt_s(self) -> float:
        """Sample time, s."""
        return self._dt_s

    @property
    def wheelbase_m(self) -> float:
        """Wheelbase a + b, m."""
        return self._wheelbase_m

    @property
    def batch(self) -> int | None:
        """Number of independent runs, or None for one run."""
        return self._batch

    @property
    def sigma_m(self) -> float:
        """Standard deviation of every track, m."""
        return self._sigma_m

    @property
    def phi(self) -> float:
        """One-step autocorrelation exp(-alpha V dt)."""
        return self._phi

    @property
    def delay_steps(self) -> int:
        """Nose-to-main delay actually applied, in steps (0 with ``tracks='independent'``)."""
        return self._delay_steps

    @property
    def delay_s(self) -> float:
        """Nose-to-main delay actually applied, ``delay_steps * dt_s``, s."""
        return self._delay_steps * self._dt_s

    @property
    def steps_generated(self) -> int:
        """Number of steps already returned (the start step of the next block)."""
        return self._k

    def _draw_until(self, end: int) -> None:
        """Extend the unit-sample buffer so that it covers indices up to ``end - 1``."""
        count = end - self._n_drawn
        if count <= 0:
            return
        noise = np.stack([rng.standard_normal((count, _N_UNIT)) for rng in self._rngs], axis=1)
        if self._n_drawn == 0:
            first = noise[:1]  # stationary initial state, N(0, 1)
            new = np.concatenate([first, ou_propagate(first[0], noise[1:], self._phi,
                                                      self._gain)], axis=0)
        else:
            new = ou_propagate(self._buf[-1], noise, self._phi, self._gain)
        self._buf = np.concatenate([self._buf, new], axis=0)
        self._n_drawn = end

    def generate(self, n_steps: int) -> RunwayBlock:
        """Return the next ``n_steps`` samples of elevation and rate.

        Returns
        -------
        RunwayBlock
            Arrays of shape (n_steps, 3), or (n_steps, batch, 3) with a batch.

        """
        n = check_n_steps(n_steps)
        nd = self._delay_steps
        self._draw_until(self._k + n + 1 + nd)
        win = self._buf[:n + 1 + nd]
        nose = win[nd:, :, 0]
        shared = win[:n + 1, :, 0] if self._params.tracks == 'delayed' else win[:n + 1, :, 1]
        left = self._w_shared * shared + self._w_own * win[:n + 1, :, 2]
        right = self._w_shared * shared + self._w_own * win[:n + 1, :, 3]
        z = self._sigma_m * np.stack([nose, left, right], axis=-1)
        elevation = z[:-1]
        rate = (z[1:] - z[:-1]) / self._dt_s
        if self._batch is None:
            elevation, rate = elevation[:, 0], rate[:, 0]
        block = RunwayBlock(np.ascontiguousarray(elevation), np.ascontiguousarray(rate),
                            self._k, self._dt_s)
        self._buf = self._buf[n:].copy()
        self._k += n
        return block

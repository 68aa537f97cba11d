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

"""ISO 2631-1:1997 whole-body vibration: frequency weightings Wk and We, and ride metrics.

Pure (numpy, scipy). The weightings are built from the standard's analog definition
(Annex A): a band-limiting high pass (f1, Q1) and low pass (f2, Q2), an
acceleration-velocity transition (f3, f4, Q4) and, for Wk, an upward step (f5, Q5, f6, Q6):

    Hh = s^2 / (s^2 + w1 s/Q1 + w1^2)          Hl = w2^2 / (s^2 + w2 s/Q2 + w2^2)
    Ht = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)
    Hs = (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2)       (w = 2 pi f)

with Q1 = Q2 = 1/sqrt(2) and the constants of :data:`WK` and :data:`WE` (ISO 2631-1 Table
A.2, restated with the same values in ISO 8041 Table 3.1 as quoted in the Larson Davis
HVM200 manual, manualshive.com/en/manual/larson-davis/hvm200/3698114?page=33). Hs as written
has gain (f5/f6)^2 = 0.50 at low frequency and 1 above f6; that is what the standard's
tabulated Wk (0.482 at 1 Hz, 1.054 at 6.3 Hz) requires, and the analog response matches
those tables to their rounding (test/gear_hil/analysis/test_iso2631.py).

Discretisation: each section goes through the bilinear transform
(``scipy.signal.bilinear_zpk``) with every characteristic frequency pre-warped,
w -> 2 fs tan(w / (2 fs)), so that f1..f6 land exactly where the standard puts them at any
sample rate; the sections are combined into second-order sections (``zpk2sos``) and applied
with ``scipy.signal.sosfilt``. The bilinear transform maps infinite frequency to Nyquist,
so the digital response falls below the analog one near fs/2: at fs = 1 kHz (dt = 1 ms)
Wk and We are within 0.75 % of the analog definition up to 63 Hz and 1.4 % low at 80 Hz,
the top of the standard's 0.5-80 Hz range (tested); the airframe responses of this project
lie below 30 Hz. The low-pass corner f2 = 100 Hz must lie below Nyquist, so fs must exceed
200 Hz.

Metrics (ISO 2631-1 clause 6): weighted r.m.s. a_w, the vibration dose value
VDV = (integral of a_w^4 dt)^(1/4) and the maximum transient vibration value MTVV, the
largest 1 s running r.m.s. (linear integration over the preceding 1 s). The filter runs
from the first sample; the metrics use the samples from ``settle_s`` on, so its start
transient (the 0.4 Hz high pass decays as exp(-1.78 t)) is left out with the settling.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from scipy import signal

__all__ = ['WE', 'WK', 'WEIGHTINGS', 'RideComfort', 'Weighting', 'analog_response',
           'comfort', 'digital_sos', 'weigh']

_Q1 = 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class Weighting:
    """One ISO 2631-1 frequency weighting (Annex A); ``None`` for an absent section.

    Parameters
    ----------
    name : str
        e.g. ``'Wk'``.
    f1_hz, f2_hz : float
        Band-limiting high-pass and low-pass corner frequencies (Q1 = Q2 = 1/sqrt(2)).
    f3_hz, f4_hz, q4 : float or None
        Acceleration-velocity transition.
    f5_hz, q5, f6_hz, q6 : float or None
        Upward step.

    """

    name: str
    f1_hz: float
    f2_hz: float
    f3_hz: float | None = None
    f4_hz: float | None = None
    q4: float | None = None
    f5_hz: float | None = None
    q5: float | None = None
    f6_hz: float | None = None
    q6: float | None = None

    def __post_init__(self) -> None:
        pairs = [('f1_hz', self.f1_hz), ('f2_hz', self.f2_hz)]
        for group in (('f3_hz', 'f4_hz', 'q4'), ('f5_hz', 'q5', 'f6_hz', 'q6')):
            values = [getattr(self, k) for k in group]
            if any(v is None for v in values) and not all(v is None for v in values):
                raise ValueError(f'{self.name}: give all of {", ".join(group)} or none')
            pairs += [(k, v) for k, v in zip(group, values) if v is not None]
        for key, value in pairs:
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f'{self.name}.{key}: must be a finite number > 0, got {value!r}')
        if not self.f1_hz < self.f2_hz:
            raise ValueError(f'{self.name}: f1_hz must be below f2_hz')


#: Vertical (z) acceleration, seated, health and comfort (ISO 2631-1 Table A.2).
WK = Weighting('Wk', 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91)
#: Rotational acceleration (rx, ry, rz), seated, comfort; input rad/s^2 (Table A.2).
WE = Weighting('We', 0.4, 100.0, 1.0, 1.0, 0.63)
WEIGHTINGS = {'Wk': WK, 'We': WE}


def _sections(w: Weighting, omega):
    """Analog (zeros, poles, gain) of each section, with frequencies mapped by ``omega``."""
    w1, w2 = omega(w.f1_hz), omega(w.f2_hz)
    out = [(np.zeros(2), np.roots([1.0, w1 / _Q1, w1 * w1]), 1.0),
           (np.zeros(0), np.roots([1.0, w2 / _Q1, w2 * w2]), w2 * w2)]
    if w.f3_hz is not None:
        w3, w4 = omega(w.f3_hz), omega(w.f4_hz)
        out.append((np.array([-w3]), np.roots([1.0, w4 / w.q4, w4 * w4]), w4 * w4 / w3))
    if w.f5_hz is not None:
        w5, w6 = omega(w.f5_hz), omega(w.f6_hz)
        out.append((np.roots([1.0, w5 / w.q5, w5 * w5]), np.roots([1.0, w6 / w.q6, w6 * w6]),
                    1.0))
    return out


def analog_response(w: Weighting, f_hz) -> np.ndarray:
    """Complex analog response H(j 2 pi f) of the weighting (the standard's definition)."""
    f = np.asarray(f_hz, float)
    s = 2j * np.pi * f
    h = np.ones_like(s)
    for z, p, k in _sections(w, lambda hz: 2.0 * np.pi * hz):
        h = h * k * np.prod(s[..., None] - z, axis=-1) / np.prod(s[..., None] - p, axis=-1)
    return h


def _check_fs(w: Weighting, fs_hz: float) -> None:
    if not (isinstance(fs_hz, (int, float)) and math.isfinite(fs_hz)):
        raise ValueError(f'sample rate must be a finite number, got {fs_hz!r}')
    if not fs_hz > 2.0 * w.f2_hz:
        raise ValueError(f'{w.name} needs a sample rate above {2 * w.f2_hz:g} Hz (its band '
                         f'limit is {w.f2_hz:g} Hz), got {fs_hz:g} Hz')


def digital_sos(w: Weighting, fs_hz: float) -> np.ndarray:
    """Second-order sections of the weighting at sample rate ``fs_hz`` (bilinear, pre-warped).

    Raises
    ------
    ValueError
        ``fs_hz`` is not above twice the band limit f2 (200 Hz for Wk and We).

    """
    _check_fs(w, fs_hz)
    zeros, poles, gain = [], [], 1.0
    for z, p, k in _sections(w, lambda hz: 2.0 * fs_hz * math.tan(math.pi * hz / fs_hz)):
        zd, pd, kd = signal.bilinear_zpk(z, p, k, fs_hz)
        zeros.append(zd)
        poles.append(pd)
        gain *= kd
    return signal.zpk2sos(np.concatenate(zeros), np.concatenate(poles), gain)


def weigh(x, fs_hz: float, w: Weighting) -> np.ndarray:
    """Frequency-weight a uniformly sampled signal (filter state zero before the first sample)."""
    x = np.asarray(x, float)
    if x.ndim != 1:
        raise ValueError(f'weigh needs a 1-D signal, got shape {x.shape}')
    return signal.sosfilt(digital_sos(w, fs_hz), x)


@dataclass(frozen=True)
class RideComfort:
    """ISO 2631-1 metrics of one weighted signal (units of the input: m/s^2 or rad/s^2).

    Attributes
    ----------
    weighting : str
        ``Wk`` or ``We``.
    rms : float
        Weighted r.m.s. a_w.
    vdv : float
        Vibration dose value, (integral of a_w^4 dt)^(1/4), unit * s^(1/4).
    mtvv : float
        Largest 1 s running r.m.s.; NaN when less than 1 s is analysed.
    peak : float
        Largest |a_w|.
    crest : float
        peak / rms (the standard's basic method holds for crest <= 9).
    duration_s : float
        Time analysed (samples x 1/fs).

    """

    weighting: str
    rms: float
    vdv: float
    mtvv: float
    peak: float
    crest: float
    duration_s: float

    def as_dict(self) -> dict:
        """Return the metrics as a plain dict (JSON-ready)."""
        return {'weighting': self.weighting, 'rms': self.rms, 'vdv': self.vdv,
                'mtvv': self.mtvv, 'peak': self.peak, 'crest': self.crest,
                'duration_s': self.duration_s}


def comfort(x, fs_hz: float, w: Weighting, skip: int = 0, tau_s: float = 1.0) -> RideComfort:
    """Weight ``x`` with ``w`` and return its ISO 2631-1 metrics over ``x[skip:]``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Uniformly sampled acceleration (m/s^2, or rad/s^2 for We) from the run's start.
    fs_hz : float
        Sample rate.
    w : Weighting
        ``WK`` or ``WE``.
    skip : int
        Leading samples weighted but left out of the metrics (the settling time).
    tau_s : float
        Integration time of the running r.m.s. for MTVV (the standard's 1 s).

    """
    x = np.asarray(x, float)
    if x.ndim != 1:
        raise ValueError(f'comfort needs a 1-D signal, got shape {x.shape}')
    if not 0 <= skip < len(x):
        raise ValueError(f'skip = {skip} leaves no sample of {len(x)} to analyse')
    if not tau_s > 0:
        raise ValueError(f'tau_s must be > 0, got {tau_s!r}')
    aw = weigh(x, fs_hz, w)[skip:]
    dt = 1.0 / fs_hz
    peak = float(max(np.max(aw), -np.min(aw)))
    sq = np.square(aw, out=aw)
    rms = math.sqrt(float(np.sum(sq)) / len(sq))
    vdv = (float(np.dot(sq, sq)) * dt) ** 0.25
    window = int(round(tau_s * fs_hz))
    if len(sq) >= window:
        cums = np.concatenate([[0.0], np.cumsum(sq)])
        mtvv = math.sqrt(max(0.0, float(np.max(cums[window:] - cums[:-window])) / window))
    else:
        mtvv = math.nan
    return RideComfort(w.name, rms, vdv, mtvv, peak, peak / rms if rms > 0 else math.nan,
                       len(aw) * dt)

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

"""Tests of runway_gen.shaping: exact OU recursion, spectra, autocorrelation."""

import math

import numpy as np
import pytest
from runway_gen.shaping import (autocorrelation, ou_coefficients, ou_propagate,
                                psd_one_sided_per_hz, psd_two_sided, simulate_unit_ou)
from scipy import integrate, signal

ALPHA = 0.127
V = 18.0
A = ALPHA * V  # corner alpha V, rad/s


def test_coefficients_are_exact_and_accurate_at_small_dt():
    phi, gain = ou_coefficients(ALPHA, V, 0.02)
    assert phi == pytest.approx(math.exp(-A * 0.02), rel=1e-15)
    assert phi ** 2 + gain ** 2 == pytest.approx(1.0, rel=1e-15)
    # At tiny dt sqrt(1 - phi^2) ~ sqrt(2 a dt): the expm1 form keeps full precision.
    _, gain = ou_coefficients(ALPHA, V, 1e-12)
    assert gain == pytest.approx(math.sqrt(2.0 * A * 1e-12), rel=1e-9)
    with pytest.raises(ValueError):
        ou_coefficients(ALPHA, V, 0.0)


def test_propagate_matches_the_recursion_and_is_chunk_invariant():
    rng = np.random.default_rng(5)
    phi, gain = ou_coefficients(ALPHA, V, 0.01)
    noise = rng.standard_normal((500, 2, 3))
    z_prev = rng.standard_normal((2, 3))
    ref = np.empty_like(noise)
    state = z_prev
    for k in range(noise.shape[0]):
        state = phi * state + gain * noise[k]
        ref[k] = state
    whole = ou_propagate(z_prev, noise, phi, gain)
    np.testing.assert_allclose(whole, ref, rtol=0.0, atol=1e-14)
    parts, state = [], z_prev
    for lo, hi in [(0, 1), (1, 8), (8, 500)]:
        parts.append(ou_propagate(state, noise[lo:hi], phi, gain))
        state = parts[-1][-1]
    assert np.array_equal(np.concatenate(parts), whole)
    assert ou_propagate(z_prev, noise[:0], phi, gain).shape == (0, 2, 3)


@pytest.mark.parametrize('dt_s', [1e-3, 0.02, 1.0])
def test_unit_process_is_stationary_with_unit_variance_at_any_dt(dt_s):
    # 20000 independent sequences of 3 samples: the first sample (stationary start) and
    # the later ones all have variance 1; lag-1 correlation is phi. With M = 20000
    # samples the standard error of a variance is sqrt(2 / M) = 1.0 %, of a correlation
    # at most 1 / sqrt(M) = 0.7 %; the tolerance is 5 of them.
    m = 20000
    phi, gain = ou_coefficients(ALPHA, V, dt_s)
    z = simulate_unit_ou(3, phi, gain, np.random.default_rng(11), size=(m,))
    assert z.shape == (3, m)
    for k in range(3):
        assert np.mean(z[k] ** 2) == pytest.approx(1.0, abs=5 * math.sqrt(2.0 / m))
    assert np.mean(z[0] * z[1]) == pytest.approx(phi, abs=5 / math.sqrt(m))


def test_two_sided_psd_integrates_to_the_variance():
    sigma = 0.016
    total, _ = integrate.quad(lambda w: psd_two_sided(w, sigma, ALPHA, V), -np.inf, np.inf)
    assert total / (2.0 * np.pi) == pytest.approx(sigma ** 2, rel=1e-8)
    assert psd_two_sided(0.0, sigma, ALPHA, V) == pytest.approx(2.0 * sigma ** 2 / A)


def test_one_sided_per_hz_psd_integrates_to_the_variance():
    sigma = 0.008
    total, _ = integrate.quad(lambda f: psd_one_sided_per_hz(f, sigma, ALPHA, V),
                              0.0, np.inf, epsabs=0.0, epsrel=1e-10)
    assert total == pytest.approx(sigma ** 2, rel=1e-8)
    f = np.array([0.0, 0.1, 1.0, 10.0])
    np.testing.assert_allclose(psd_one_sided_per_hz(f, sigma, ALPHA, V),
                               2.0 * psd_two_sided(2.0 * np.pi * f, sigma, ALPHA, V))


@pytest.mark.parametrize('tau_s', [0.0, 0.1, 0.5, 2.0])
def test_autocorrelation_is_the_inverse_transform_of_eq_23(tau_s):
    sigma = 0.004
    # R(tau) = (1 / pi) * integral_0^inf psi(w) cos(w tau) dw (psi is even).
    if tau_s == 0.0:
        val, _ = integrate.quad(lambda w: psd_two_sided(w, sigma, ALPHA, V), 0.0, np.inf,
                                epsabs=0.0, epsrel=1e-10)
    else:
        val, _ = integrate.quad(lambda w: psd_two_sided(w, sigma, ALPHA, V), 0.0, np.inf,
                                weight='cos', wvar=tau_s, epsabs=1e-16)
    assert val / np.pi == pytest.approx(autocorrelation(tau_s, sigma, ALPHA, V), rel=1e-6)
    assert autocorrelation(-tau_s, sigma, ALPHA, V) == autocorrelation(tau_s, sigma, ALPHA, V)


def welch_band_check(x, dt_s, sigma, alpha, speed, nperseg, f_lo, f_hi, n_bands=6):
    """Compare the Welch PSD of the columns of x (time-major) with eq. 23, band by band.

    Tolerance, per log-spaced sub-band of M Welch bins averaged over K segments in all:
    one bin of a Hann / 50 %-overlap Welch estimate has relative variance 1.056 / K
    (overlap correlation 0.167^2, Welch 1967); Hann makes adjacent bins correlated
    (coefficient 0.44), so the mean of M bins has relative variance at most
    2 * 1.056 / (K M). Allowed: 4 such standard errors + 1 % for aliasing (at most
    (pi f dt)^2 / sin^2(pi f dt) - 1 = 0.5 % at f_hi * dt = 0.04) and window leakage.
    Returns the worst |ratio - 1| and its allowance.
    """
    f, pxx = signal.welch(x, fs=1.0 / dt_s, nperseg=nperseg, axis=0)
    n_seg = (x.shape[0] - nperseg) // (nperseg // 2) + 1
    k_total = n_seg * int(np.prod(x.shape[1:]))
    ratio = pxx.reshape(pxx.shape[0], -1).mean(axis=1) / psd_one_sided_per_hz(
        f, sigma, alpha, speed)
    edges = np.geomspace(f_lo, f_hi, n_bands + 1)
    worst = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (f >= lo) & (f < hi)
        m = int(sel.sum())
        assert m >= 3
        tol = 4.0 * math.sqrt(2.0 * 1.056 / (k_total * m)) + 0.01
        err = abs(ratio[sel].mean() - 1.0)
        assert err < tol, f'band {lo:.3g}-{hi:.3g} Hz: ratio {ratio[sel].mean():.4f}, ' \
                          f'allowed 1 +- {tol:.4f}'
        worst.append(err)
    return max(worst)


def test_welch_psd_of_the_shaping_filter_matches_eq_23():
    # Grade D at 18 m/s: corner alpha V / 2 pi = 0.36 Hz. dt = 20 ms (Nyquist 25 Hz);
    # band 0.02-2 Hz, from 4 bins of 0.005 Hz (200 s segments) to 1 / 12.5 of Nyquist.
    sigma, dt_s, nperseg = 0.016, 0.02, 10000
    phi, gain = ou_coefficients(ALPHA, V, dt_s)
    z = sigma * simulate_unit_ou(50000, phi, gain, np.random.default_rng(2), size=(64,))
    welch_band_check(z, dt_s, sigma, ALPHA, V, nperseg, 0.02, 2.0)

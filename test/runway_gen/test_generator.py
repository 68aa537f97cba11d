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

"""Tests of runway_gen.generator: statistics, track layout, streaming and seeding.

Statistical tolerances. For a stationary OU track of correlation time 1 / (alpha V)
observed for T seconds, the mean of z^2 estimates sigma^2 with relative standard error
sqrt(2 (1 + phi^2) / ((1 - phi^2) N)) over N samples (-> sqrt(2 / (alpha V T)) at small
dt); a sample correlation between two tracks at one lag has standard error at most
sqrt(1 / (alpha V T)) (Bartlett). With R independent runs these shrink by sqrt(R). Each
check allows 4 such standard errors.
"""

import math

from gear_hil.base.errors import ParameterError
import numpy as np
import pytest
from runway_gen import GRADES, RunwayBlock, RunwayGenerator, RunwayParams, RunwaySource
from runway_gen.generator import quantise_delay
from runway_gen.shaping import psd_one_sided_per_hz
from scipy import signal

WHEELBASE_M = 9.70  # a + b of Table 2


def sigma_rel_se(phi, n_samples, n_runs):
    """Return the standard error of sqrt(mean z^2) / sigma for n_runs independent AR(1) runs."""
    var_rel = 2.0 * (1.0 + phi ** 2) / ((1.0 - phi ** 2) * n_samples * n_runs)
    return 0.5 * math.sqrt(var_rel)


def corr_se(params, duration_s, n_runs):
    """Upper bound on the standard error of a sample correlation between two tracks."""
    return math.sqrt(1.0 / (params.corner_rad_per_s * duration_s * n_runs))


def lag_corr(x, y, max_lag):
    """Normalised cross-correlation E[x(t) y(t + lag)] / sigma^2 for lags 0..max_lag.

    x, y: shape (n, batch); the mean is known to be zero, so it is not removed.
    """
    n = x.shape[0]
    norm = math.sqrt(np.mean(x ** 2) * np.mean(y ** 2))
    return np.array([np.mean(x[:n - lag] * y[lag:]) for lag in range(max_lag + 1)]) / norm


# --- variance: Table 1 sigma for every grade, independent of dt --------------------------

@pytest.mark.parametrize('dt_s, n_steps', [(0.001, 200_000), (0.02, 10_000)])
@pytest.mark.parametrize('grade', list(GRADES))
def test_sigma_matches_table_1_at_any_dt(grade, dt_s, n_steps):
    # 200 s of taxiing at 18 m/s, 16 runs x 3 independent tracks: alpha V T = 457 per
    # track, relative standard error of sigma ~0.7 %, tolerance 4 of them (~2.7 %).
    params = RunwayParams(grade=grade, seed=10 * 'ABCDE'.index(grade) + int(dt_s * 1000))
    gen = RunwayGenerator(params, dt_s, WHEELBASE_M, batch=16)
    sum_sq, chunk = np.zeros(3), 20_000
    for start in range(0, n_steps, chunk):
        z = gen.generate(min(chunk, n_steps - start)).elevation_m
        sum_sq += np.sum(z ** 2, axis=(0, 1))
    sigma_hat = math.sqrt(sum_sq.sum() / (3 * 16 * n_steps))
    tol = 4.0 * sigma_rel_se(gen.phi, n_steps, 3 * 16)
    assert sigma_hat / GRADES[grade].sigma_m == pytest.approx(1.0, abs=tol)


@pytest.mark.parametrize('tracks', ['independent', 'delayed'])
@pytest.mark.parametrize('dt_s', [0.001, 1.0])
def test_stationary_from_the_first_step(tracks, dt_s):
    # 4000 runs x 3 tracks at t = 0 and at t = dt: standard error of sigma
    # 1 / sqrt(2 * 12000) = 0.65 %. The step rate (z1 - z0) / dt has variance
    # 2 sigma^2 (1 - phi) / dt^2. dt = 1 s (phi = 0.10) shows the exact discretisation.
    params = RunwayParams(grade='C', tracks=tracks, coherence=0.5, seed=7)
    gen = RunwayGenerator(params, dt_s, WHEELBASE_M, batch=4000)
    block = gen.generate(2)
    se = 1.0 / math.sqrt(2.0 * 4000 * 3)
    for k in range(2):
        sigma_hat = math.sqrt(np.mean(block.elevation_m[k] ** 2))
        assert sigma_hat / 0.008 == pytest.approx(1.0, abs=4 * se)
    rate_sd = 0.008 * math.sqrt(2.0 * (1.0 - gen.phi)) / dt_s
    assert math.sqrt(np.mean(block.rate_m_per_s[0] ** 2)) / rate_sd == pytest.approx(
        1.0, abs=4 * se)


def test_welch_psd_of_every_track_matches_eq_23():
    # Grade C at 5 m/s: corner alpha V / 2 pi = 0.10 Hz. dt = 20 ms, 1200 s runs, 400 s
    # Hann segments (0.0025 Hz bins, 5 per track), 16 runs x 3 tracks: K = 240 segments.
    # Per sub-band of M bins the mean ratio has standard error <= sqrt(2 * 1.056 / (K M))
    # (see test_shaping.welch_band_check); allowed 4 of them + 1 % (aliasing <= 0.5 %
    # at 2 Hz = Nyquist / 12.5). One-sided per hertz: G(f) = 2 psi(2 pi f).
    params = RunwayParams(grade='C', speed_m_per_s=5.0, coherence=0.3, seed=3)
    dt_s, nperseg = 0.02, 20_000
    z = RunwayGenerator(params, dt_s, WHEELBASE_M, batch=16).generate(60_000).elevation_m
    f, pxx = signal.welch(z, fs=1.0 / dt_s, nperseg=nperseg, axis=0)
    k_total = 5 * 16 * 3
    ratio = pxx.reshape(len(f), -1).mean(axis=1) / psd_one_sided_per_hz(
        f, 0.008, params.alpha_rad_per_m, params.speed_m_per_s)
    edges = np.geomspace(0.01, 2.0, 7)
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (f >= lo) & (f < hi)
        tol = 4.0 * math.sqrt(2.0 * 1.056 / (k_total * sel.sum())) + 0.01
        assert ratio[sel].mean() == pytest.approx(1.0, abs=tol), (lo, hi)


# --- track layout ------------------------------------------------------------------------

def test_delay_is_quantised_to_whole_steps():
    params = RunwayParams(tracks='delayed')
    gen = RunwayGenerator(params, 0.02, WHEELBASE_M)
    exact = WHEELBASE_M / 18.0  # 0.5389 s = 26.94 steps
    assert gen.delay_steps == 27 == quantise_delay(exact, 0.02)
    assert gen.delay_s == pytest.approx(0.54)
    assert abs(gen.delay_s - exact) <= 0.5 * gen.dt_s
    assert quantise_delay(0.25, 0.1) == 3  # halves round up
    assert RunwayGenerator(RunwayParams(), 0.02, WHEELBASE_M).delay_steps == 0


def test_delayed_cross_correlation_peaks_at_the_wheelbase_transit():
    # gamma = 0.5: corr(nose(t), left(t + D)) = sqrt(0.5) = 0.707, and
    # sqrt(0.5) exp(-alpha V |lag - D|) elsewhere. 16 runs x 200 s.
    gamma, dt_s, n = 0.5, 0.02, 10_000
    params = RunwayParams(tracks='delayed', coherence=gamma, seed=21)
    gen = RunwayGenerator(params, dt_s, WHEELBASE_M, batch=16)
    z = gen.generate(n).elevation_m
    c = lag_corr(z[:, :, 0], z[:, :, 1], 60)
    assert abs(int(np.argmax(c)) - round(WHEELBASE_M / 18.0 / dt_s)) <= 1
    assert int(np.argmax(c)) == gen.delay_steps
    assert c.max() == pytest.approx(math.sqrt(gamma), abs=4 * corr_se(params, n * dt_s, 16))
    # The right main is delayed the same way.
    c_r = lag_corr(z[:, :, 0], z[:, :, 2], 60)
    assert int(np.argmax(c_r)) == gen.delay_steps


def test_delayed_full_coherence_gives_one_profile_delayed_for_the_mains():
    gen = RunwayGenerator(RunwayParams(tracks='delayed', coherence=1.0, seed=4), 0.001,
                          WHEELBASE_M)
    z = gen.generate(3000).elevation_m
    nd = gen.delay_steps
    assert nd == 539
    assert np.array_equal(z[:, 1], z[:, 2])
    assert np.array_equal(z[nd:, 1], z[:-nd, 0])


def test_independent_nose_is_uncorrelated_with_the_mains():
    params = RunwayParams(coherence=1.0, seed=8)
    gen = RunwayGenerator(params, 0.02, WHEELBASE_M, batch=16)
    n = 10_000
    z = gen.generate(n).elevation_m
    tol = 4 * corr_se(params, n * gen.dt_s, 16)
    for main in (1, 2):
        assert np.max(np.abs(lag_corr(z[:, :, 0], z[:, :, main], 60))) < tol
        assert np.max(np.abs(lag_corr(z[:, :, main], z[:, :, 0], 60))) < tol


@pytest.mark.parametrize('tracks', ['independent', 'delayed'])
@pytest.mark.parametrize('gamma', [0.0, 0.5, 1.0])
def test_left_right_correlation_is_the_coherence(tracks, gamma):
    params = RunwayParams(tracks=tracks, coherence=gamma, seed=30)
    gen = RunwayGenerator(params, 0.02, WHEELBASE_M, batch=16)
    n = 10_000
    z = gen.generate(n).elevation_m
    left, right = z[:, :, 1], z[:, :, 2]
    if gamma == 1.0:
        assert np.array_equal(left, right)
        return
    c = lag_corr(left, right, 10)
    tol = 4 * corr_se(params, n * 0.02, 16)
    assert c[0] == pytest.approx(gamma, abs=tol)
    # At every lag: gamma * exp(-alpha V tau).
    expected = gamma * np.exp(-params.corner_rad_per_s * 0.02 * np.arange(11))
    np.testing.assert_allclose(c, expected, atol=tol)


# --- streaming, rate convention, seeding, shapes -----------------------------------------

@pytest.mark.parametrize('tracks', ['independent', 'delayed'])
@pytest.mark.parametrize('batch', [None, 3])
def test_chunked_generation_is_bit_identical(tracks, batch):
    # dt = 1 ms: the delayed layout keeps 539 + 1 samples of lookahead, more than a chunk.
    params = RunwayParams(tracks=tracks, coherence=0.4, seed=12)
    whole = RunwayGenerator(params, 0.001, WHEELBASE_M, batch=batch).generate(1000)
    gen = RunwayGenerator(params, 0.001, WHEELBASE_M, batch=batch)
    parts = [gen.generate(k) for k in (1, 7, 0, 992)]
    assert [p.start_step for p in parts] == [0, 1, 8, 8]
    assert gen.steps_generated == 1000
    for name in ('elevation_m', 'rate_m_per_s'):
        assert np.array_equal(np.concatenate([getattr(p, name) for p in parts]),
                              getattr(whole, name))
    assert np.array_equal(np.concatenate([p.time_s for p in parts]), whole.time_s)


def test_rate_is_the_forward_difference_across_blocks():
    gen = RunwayGenerator(RunwayParams(tracks='delayed', seed=2), 0.01, WHEELBASE_M)
    first, second = gen.generate(50), gen.generate(50)
    z = np.concatenate([first.elevation_m, second.elevation_m])
    rate = np.concatenate([first.rate_m_per_s, second.rate_m_per_s])
    np.testing.assert_allclose(rate[:-1], np.diff(z, axis=0) / 0.01, rtol=1e-12, atol=1e-15)
    assert first.rate_m_per_s[-1] == pytest.approx(
        (second.elevation_m[0] - first.elevation_m[-1]) / 0.01)


def test_same_seed_reproduces_and_different_seeds_differ():
    def run(seed):
        return RunwayGenerator(RunwayParams(seed=seed), 0.02, WHEELBASE_M).generate(200)
    a, b, c = run(5), run(5), run(6)
    assert np.array_equal(a.elevation_m, b.elevation_m)
    assert np.array_equal(a.rate_m_per_s, b.rate_m_per_s)
    assert not np.any(a.elevation_m == c.elevation_m)


@pytest.mark.parametrize('tracks', ['independent', 'delayed'])
def test_batch_member_i_is_the_single_run_with_seed_plus_i(tracks):
    params = RunwayParams(tracks=tracks, coherence=0.5, seed=40)
    block = RunwayGenerator(params, 0.005, WHEELBASE_M, batch=4).generate(300)
    assert block.elevation_m.shape == (300, 4, 3)
    assert block.rate_m_per_s.shape == (300, 4, 3)
    for i in range(4):
        single = RunwayGenerator(params.replace(seed=40 + i), 0.005, WHEELBASE_M).generate(300)
        assert np.array_equal(block.elevation_m[:, i], single.elevation_m)
        assert np.array_equal(block.rate_m_per_s[:, i], single.rate_m_per_s)
    assert not np.array_equal(block.elevation_m[:, 0], block.elevation_m[:, 1])


def test_shapes_time_and_protocol():
    gen = RunwayGenerator(RunwayParams(), 0.01, WHEELBASE_M)
    assert isinstance(gen, RunwaySource)
    block = gen.generate(5)
    assert isinstance(block, RunwayBlock)
    assert block.elevation_m.shape == (5, 3) and block.n_steps == 5
    np.testing.assert_allclose(block.time_s, [0.0, 0.01, 0.02, 0.03, 0.04])
    later = gen.generate(2)
    assert later.t0_s == pytest.approx(0.05)
    assert gen.generate(0).elevation_m.shape == (0, 3)
    assert RunwayGenerator(RunwayParams(), 0.01, WHEELBASE_M, batch=1).generate(4) \
        .elevation_m.shape == (4, 1, 3)
    with pytest.raises(ValueError):
        block.elevation_m[0, 0] = 1.0  # read-only


def test_custom_sigma_and_zero_coherence_scaling():
    params = RunwayParams(grade='custom', sigma_m=0.05, seed=1)
    base = RunwayGenerator(params.replace(grade='custom', sigma_m=1.0), 0.02,
                           WHEELBASE_M).generate(100).elevation_m
    scaled = RunwayGenerator(params, 0.02, WHEELBASE_M).generate(100).elevation_m
    np.testing.assert_allclose(scaled, 0.05 * base, rtol=1e-15)


@pytest.mark.parametrize('kwargs, field', [
    ({'dt_s': 0.0}, 'dt_s'),
    ({'dt_s': float('inf')}, 'dt_s'),
    ({'wheelbase_m': -1.0}, 'wheelbase_m'),
    ({'batch': 0}, 'batch'),
    ({'batch': 2.0}, 'batch'),
])
def test_invalid_arguments_name_the_argument(kwargs, field):
    args = {'params': RunwayParams(), 'dt_s': 0.01, 'wheelbase_m': WHEELBASE_M, **kwargs}
    with pytest.raises(ParameterError) as exc_info:
        RunwayGenerator(**args)
    assert exc_info.value.field == field


def test_invalid_step_count():
    gen = RunwayGenerator(RunwayParams(), 0.01, WHEELBASE_M)
    for bad in (-1, 2.5, True):
        with pytest.raises(ParameterError) as exc_info:
            gen.generate(bad)
        assert exc_info.value.field == 'n_steps'

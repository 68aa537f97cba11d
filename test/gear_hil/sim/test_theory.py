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

"""Proof (a): the passive simulator against the exact stationary covariance.

Tolerances come from the runs themselves: each run of a batch of independent seeds gives
one mean-square estimate per signal, and the batch mean is compared with theory to within
``Z`` standard errors of that mean (plus, against continuous time, the scheme's exact
discretisation error, computed by :func:`discrete_rms`). The tests also require the
standard error to be small, so a tolerance can never be loose enough to pass anything.
"""

import math

from gear_hil.base.params import from_mapping
from gear_hil.sim.simulate import SimConfig, simulate
from gear_hil.sim.theory import continuous_rms, discrete_rms
from gear_sim import OUTPUTS, PlantParams
import numpy as np
import pytest

Z = 4.5  # standard errors: a false failure about once in 10^5 per signal
P = PlantParams()


def _batch_ms(grade, speed, duration, batch, coherence=0.0, dt=0.001):
    cfg = from_mapping(SimConfig, {'mode': 'passive', 'dt_s': dt, 'duration_s': duration,
                                   'settle_s': 8.0, 'runway': {
                                       'grade': grade, 'speed_m_per_s': speed, 'seed': 11,
                                       'coherence': coherence}})
    res = simulate(cfg, batch=batch)
    ms = res.moments.mean_square  # (batch, n_signals)
    return cfg, ms.mean(axis=0), ms.std(axis=0, ddof=1) / math.sqrt(batch)


CASES = [('D', 18.0, 100.0, 32, 0.0), ('B', 5.0, 300.0, 32, 0.0), ('C', 18.0, 100.0, 32, 0.5)]


@pytest.fixture(scope='module', params=CASES, ids=lambda c: f'{c[0]}-{c[1]:g}mps-coh{c[4]:g}')
def run(request):
    grade, speed, duration, batch, coh = request.param
    cfg, mean, se = _batch_ms(grade, speed, duration, batch, coh)
    sigma = cfg.runway.effective_sigma_m
    disc = discrete_rms(P, sigma, 0.127, speed, cfg.dt_s, coh)
    cont = continuous_rms(P, sigma, 0.127, speed, coh)
    return mean, se, disc, cont


def _finite_signals(theory):
    return [n for n in OUTPUTS if 0.0 < theory[n] < math.inf]


def test_every_signal_matches_the_exact_discrete_covariance(run):
    mean, se, disc, _ = run
    names = _finite_signals(disc)
    assert len(names) == len(OUTPUTS) - 3  # all but the (zero) active forces
    for n in names:
        j = OUTPUTS.index(n)
        target = disc[n] ** 2
        assert se[j] / target < 0.05, f'{n}: too few samples for a meaningful test'
        assert abs(mean[j] - target) < Z * se[j], (
            f'{n}: simulated MS {mean[j]:.6g} vs exact {target:.6g} (SE {se[j]:.2g})')


def test_finite_signals_match_the_continuous_lyapunov_solution(run):
    mean, se, disc, cont = run
    names = _finite_signals(cont)
    assert {'bounce_accel_m_per_s2', 'pitch_accel_rad_per_s2', 'roll_accel_rad_per_s2',
            'bounce_m', 'pitch_rad', 'roll_rad', 'nose_strut_m', 'left_main_strut_m',
            'right_main_strut_m', 'nose_strut_rate_m_per_s'} <= set(names)
    for n in names:
        j = OUTPUTS.index(n)
        target = cont[n] ** 2
        bias = abs(disc[n] ** 2 - target)
        assert bias / target < 0.05
        assert abs(mean[j] - target) < Z * se[j] + bias, (
            f'{n}: simulated MS {mean[j]:.6g} vs Lyapunov {target:.6g} '
            f'(SE {se[j]:.2g}, dt bias {bias:.2g})')


def test_discretisation_error_is_first_order_and_vanishes():
    cont = continuous_rms(P, 0.016, 0.127, 18.0)
    errs = {}
    for dt in (4e-4, 2e-4, 1e-4):
        d = discrete_rms(P, 0.016, 0.127, 18.0, dt)
        errs[dt] = np.array([d[n] / cont[n] - 1.0 for n in _finite_signals(cont)])
    assert np.abs(errs[1e-4]).max() < 0.003
    ratio = np.abs(errs[2e-4]) / np.maximum(np.abs(errs[1e-4]), 1e-12)
    big = np.abs(errs[2e-4]) > 1e-3
    assert np.all((ratio[big] > 1.7) & (ratio[big] < 2.3))


def test_direct_feedthrough_signals_are_infinite_in_continuous_time():
    cont = continuous_rms(P, 0.016, 0.127, 18.0)
    for g in ('nose', 'left_main', 'right_main'):
        assert cont[f'{g}_tyre_force_n'] == math.inf
        assert cont[f'{g}_unsprung_accel_m_per_s2'] == math.inf
        assert cont[f'{g}_elevation_m'] == pytest.approx(0.016, rel=1e-9)


def test_rms_scales_with_sigma():
    a = continuous_rms(P, 0.004, 0.127, 5.0)
    b = continuous_rms(P, 0.032, 0.127, 5.0)
    assert b['bounce_accel_m_per_s2'] == pytest.approx(8.0 * a['bounce_accel_m_per_s2'])

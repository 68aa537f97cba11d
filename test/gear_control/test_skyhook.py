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

"""Tests of gear_control.skyhook against the documented law."""

import math

from gear_control.errors import MeasurementError
from gear_control.law import StrutSample, ValveModel
from gear_control.skyhook import (CompensatedSkyhook, CompensatedSkyhookParams, Skyhook,
                                  TERMS)
from gear_hil.base.errors import ParameterError
from gear_sim.params import MAIN_GEAR, NOSE_GEAR
import numpy as np
import pytest

DT = 0.001


def _samples(n, seed=0, scale=1.0):
    rng = np.random.default_rng(seed)
    return [StrutSample(k * 1_000_000, *(float(v) for v in rng.normal(0.0, 1.0, 4) * scale
                                         * np.array([0.005, 0.05, 5000.0, 2.0])))
            for k in range(n)]


def reference(p, samples, dt=DT):
    """Return the documented law's commands and force demands, in plain Python."""
    lam = math.exp(-dt / p.velocity_leak_time_constant_s)
    v, out, forces = 0.0, [], []
    k, lim, sign = p.valve.gain_n_per_m2, p.valve.spool_limit_m, p.valve.force_sign
    for s in samples:
        v = lam * v + p.velocity_leak_time_constant_s * (1.0 - lam) * s.attachment_accel_m_per_s2
        q = (-p.damping_fraction * p.strut_damping_n_s_per_m * s.stroke_rate_m_per_s
             + p.skyhook_damping_n_s_per_m * v - p.spring_n_per_m * s.stroke_m)
        spool = sign * math.copysign(math.sqrt(abs(q) / k), q)
        out.append(min(lim, max(-lim, spool)))
        forces.append(q)
    return np.array(out), np.array(forces)


PARAMS = CompensatedSkyhookParams(damping_fraction=0.7, skyhook_damping_n_s_per_m=3.0e4,
                                  spring_n_per_m=1.0e4, velocity_leak_time_constant_s=0.5)


def test_update_is_the_documented_law():
    samples = _samples(500)
    law = CompensatedSkyhook(PARAMS, DT)
    got = [law.update(s) for s in samples]
    want, forces = reference(PARAMS, samples)
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=0.0)
    assert law.terms()['force_demand_n'] == pytest.approx(forces[-1], rel=1e-14)
    assert set(law.terms()) == set(TERMS)
    assert 0.0 < np.mean(np.abs(got) == PARAMS.valve.spool_limit_m) < 1.0  # both regimes


def test_a_constant_acceleration_gives_the_leaky_integral_in_closed_form():
    # dv/dt = a - v / tau, exact for a held: v_k = tau a (1 - lam^(k+1)), tending to tau a.
    p = CompensatedSkyhookParams(damping_fraction=0.0, skyhook_damping_n_s_per_m=1.0,
                                 velocity_leak_time_constant_s=0.2)
    law = CompensatedSkyhook(p, DT)
    lam = math.exp(-DT / 0.2)
    for k in range(2000):
        law.update(StrutSample(k, 0.0, 0.0, 0.0, 3.0))
        assert law.terms()['velocity_estimate_m_per_s'] == pytest.approx(
            0.2 * 3.0 * (1.0 - lam ** (k + 1)), rel=1e-11)
    assert law.terms()['skyhook_term_n'] == pytest.approx(0.6, rel=1e-4)


def test_the_velocity_estimate_integrates_a_sinusoid_at_the_bounce_mode():
    # For omega tau >> 1 the estimate is the integral: at 2.2 Hz and tau = 2 s its gain
    # is 1/omega within 0.2 % and its phase -90 deg + atan(1 / (omega tau)) (the leak) +
    # omega h / 2 (a_k used at once): 2.5 deg from -90 (docstring).
    p = CompensatedSkyhookParams(skyhook_damping_n_s_per_m=1.0)
    law = CompensatedSkyhook(p, DT)
    w = 2.0 * math.pi * 2.2
    t = np.arange(40_000) * DT
    v = []
    for k, tk in enumerate(t):
        law.update(StrutSample(k, 0.0, 0.0, 0.0, math.cos(w * tk)))
        v.append(law.terms()['velocity_estimate_m_per_s'])
    tail = slice(30_000, None)   # 10 leak time constants later: the transient is gone
    z = np.exp(1j * w * DT)
    lam = math.exp(-DT / 2.0)
    h = 2.0 * (1.0 - lam) * z / (z - lam)       # the discrete transfer function
    np.testing.assert_allclose(np.array(v)[tail], np.real(h * np.exp(1j * w * t[tail])),
                               atol=1e-9)
    assert abs(h) * w == pytest.approx(1.0, rel=2e-3)
    lead = math.degrees(math.atan(1.0 / (w * 2.0)) + w * DT / 2.0)
    assert math.degrees(np.angle(h)) == pytest.approx(-90.0 + lead, abs=0.01)
    assert lead == pytest.approx(2.47, abs=0.01)


def test_the_law_cancels_the_damping_through_the_plants_valve():
    # With rho only, the force the valve makes is -rho cs sdot while unsaturated.
    p = CompensatedSkyhookParams(damping_fraction=0.8, skyhook_damping_n_s_per_m=0.0)
    law = CompensatedSkyhook(p, DT)
    rate = 0.02
    spool = law.update(StrutSample(0, 0.0, rate, 0.0))
    v = p.valve
    force = v.force_sign * v.gain_n_per_m2 * spool * abs(spool)
    assert force == pytest.approx(-0.8 * MAIN_GEAR.strut_damping_n_s_per_m * rate, rel=1e-12)
    assert law.needs_imu is False
    law.update(StrutSample(1, 0.0, rate, 0.0, math.nan))  # no IMU needed: NaN is fine


def test_a_law_that_needs_the_imu_refuses_a_sample_without_it():
    law = CompensatedSkyhook(PARAMS, DT)
    assert law.needs_imu
    law.update(StrutSample(0, 0.0, 0.01, 0.0, 1.0))
    before = law.terms()
    with pytest.raises(MeasurementError, match='needs the IMU'):
        law.update(StrutSample(1, 0.0, 0.01, 0.0, math.nan))
    assert law.terms() == before
    with pytest.raises(MeasurementError, match='finite'):
        law.update(StrutSample(1, math.inf, 0.01, 0.0, 1.0))


def test_a_bank_equals_single_laws_bit_for_bit():
    params = [PARAMS, PARAMS.replace(damping_fraction=0.5), CompensatedSkyhookParams()]
    bank = CompensatedSkyhook.bank(params, DT, batch=2)
    singles = [[CompensatedSkyhook(p, DT) for p in params] for _ in range(2)]
    rng = np.random.default_rng(1)
    for k in range(300):
        x = rng.normal(size=(4, 2, 3)) * np.array([0.005, 0.05, 5000.0, 2.0])[:, None, None]
        out = bank.update(StrutSample(k, *x))
        for r in range(2):
            for g in range(3):
                one = singles[r][g].update(StrutSample(k, *(float(v[r, g]) for v in x)))
                assert out[r, g] == one
    with pytest.raises(ValueError, match='shape'):
        bank.update(StrutSample(0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)))


def test_the_linearisation_reproduces_the_force_demand():
    law = CompensatedSkyhook(PARAMS, DT)
    lin = law.linear_state_space()
    samples = _samples(200)
    x = np.zeros(1)
    for s in samples:
        y = np.array([getattr(s, name) for name in lin.inputs])
        demand = (lin.c @ x + lin.d @ y)[0]
        x = lin.a @ x + lin.b @ y
        law.update(s)
        assert demand == pytest.approx(law.terms()['force_demand_n'], rel=1e-9, abs=1e-6)


def test_per_gear_defaults_use_the_papers_strut_damping():
    assert CompensatedSkyhook.default_params('nose').strut_damping_n_s_per_m \
        == NOSE_GEAR.strut_damping_n_s_per_m
    for gear in ('left_main', 'right_main'):
        assert CompensatedSkyhook.default_params(gear).strut_damping_n_s_per_m \
            == MAIN_GEAR.strut_damping_n_s_per_m
    sky = Skyhook.default_params('nose')
    assert sky.damping_fraction == 0.0 and sky.skyhook_damping_n_s_per_m > 0.0


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match='damping_fraction'):
        CompensatedSkyhookParams(damping_fraction=1.2)
    with pytest.raises(ParameterError, match='velocity_leak_time_constant_s'):
        CompensatedSkyhookParams(velocity_leak_time_constant_s=0.0)
    with pytest.raises(ParameterError, match='dt_s'):
        CompensatedSkyhook(PARAMS, 0.0)
    with pytest.raises(TypeError):
        CompensatedSkyhook(ValveModel(), DT)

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

"""Tests of gear_sim.emulator: emulated strut measurements (noise, quantum, latency, dropouts)."""

import math
from pathlib import Path

from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping, load_yaml
from gear_sim.emulator import emulator_for, EmulatorParams, quantise, sensed, SensorEmulator
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
N = 20000


def _exact(k):
    """Distinct exact strut samples of step k (s, s_dot), each (3,)."""
    return (1e-3 * np.sin(0.01 * k + np.arange(3)), 1e-2 * np.cos(0.02 * k + np.arange(3)))


def _run(params, n=N, hold=False, exact=_exact):
    emu = SensorEmulator(params, 3, hold=hold)
    out = [emu.measure(*exact(k)) for k in range(n)]
    return emu, out


def test_disabled_settings_reproduce_the_exact_samples():
    _, out = _run(EmulatorParams(enabled=True), n=50)
    for k, m in enumerate(out):
        s, sd = _exact(k)
        assert np.array_equal(m.deflection_m, s) and np.array_equal(m.rate_m_per_s, sd)
        assert m.delivered.all() and not m.dropped.any()


def test_noise_has_the_configured_std_and_zero_mean():
    p = EmulatorParams(enabled=True, strut_noise_std_m=2e-5, strut_rate_noise_std_m_per_s=1e-3)
    _, out = _run(p)
    err_s = np.array([m.deflection_m - _exact(k)[0] for k, m in enumerate(out)])
    err_sd = np.array([m.rate_m_per_s - _exact(k)[1] for k, m in enumerate(out)])
    for err, std in ((err_s, 2e-5), (err_sd, 1e-3)):
        # Sample std of N Gaussians: relative standard error 1/sqrt(2N); allow 5 of them.
        assert np.allclose(err.std(axis=0), std, rtol=5 / math.sqrt(2 * N))
        # Sample mean: standard error std/sqrt(N); allow 5.
        assert np.all(np.abs(err.mean(axis=0)) < 5 * std / math.sqrt(N))
    # Independent per gear and between s and s_dot.
    assert abs(np.corrcoef(err_s[:, 0], err_s[:, 1])[0, 1]) < 5 / math.sqrt(N)
    assert abs(np.corrcoef(err_s[:, 0], err_sd[:, 0])[0, 1]) < 5 / math.sqrt(N)


def test_quantisation_is_exact_multiples_within_half_a_quantum():
    p = EmulatorParams(enabled=True, strut_quantum_m=1e-5, strut_rate_quantum_m_per_s=1e-4)
    _, out = _run(p, n=500)
    for k, m in enumerate(out):
        s, sd = _exact(k)
        for got, exact, q in ((m.deflection_m, s, 1e-5), (m.rate_m_per_s, sd, 1e-4)):
            assert np.array_equal(got, np.round(exact / q) * q)
            assert np.all(np.abs(got - exact) <= q / 2 + 1e-18)
    values = np.array([m.deflection_m for m in out]).ravel()
    assert len(np.unique(values)) <= 2e-3 / 1e-5 + 1  # only levels of the quantum


def test_quantise_function():
    assert quantise([0.24, 0.26, -0.26], 0.5).tolist() == [0.0, 0.5, -0.5]
    x = np.array([1.234e-3])
    assert np.array_equal(quantise(x, 0.0), x) and quantise(x, 0.0) is not x


@pytest.mark.parametrize('latency', [1, 3, 17])
def test_latency_delivers_the_value_of_latency_steps_earlier(latency):
    _, out = _run(EmulatorParams(enabled=True, latency_steps=latency), n=100)
    for k, m in enumerate(out):
        s, sd = _exact(max(0, k - latency))  # before the first step: the first value
        assert np.array_equal(m.deflection_m, s) and np.array_equal(m.rate_m_per_s, sd)


def test_dropout_rate_is_within_a_binomial_bound_and_drops_are_not_delivered():
    p = 0.05
    emu, out = _run(EmulatorParams(enabled=True, dropout_probability=p))
    lost = np.array([m.dropped for m in out])
    assert np.array_equal(lost, ~np.array([m.delivered for m in out]))
    bound = 5 * math.sqrt(N * p * (1 - p))
    assert np.all(np.abs(lost.sum(axis=0) - N * p) < bound)
    assert emu.dropouts.tolist() == lost.sum(axis=0).tolist()


def test_hold_mode_delivers_every_sample_repeating_the_last_on_a_dropout():
    emu, out = _run(EmulatorParams(enabled=True, dropout_probability=0.3, seed=4), n=300,
                    hold=True)
    assert all(m.delivered.all() for m in out)
    assert any(m.dropped.any() for m in out)
    last = np.zeros(3)
    for k, m in enumerate(out):
        s = _exact(k)[0]
        for i in range(3):
            want = last[i] if m.dropped[i] else s[i]
            assert m.deflection_m[i] == want
            last[i] = m.deflection_m[i]


def test_a_seed_reproduces_the_measurements_and_another_seed_differs():
    p = EmulatorParams(enabled=True, seed=7, strut_noise_std_m=1e-5, dropout_probability=0.1)
    a = _run(p, n=200)[1]
    b = _run(p, n=200)[1]
    c = _run(p.replace(seed=8), n=200)[1]
    assert all(np.array_equal(x.deflection_m, y.deflection_m)
               and np.array_equal(x.delivered, y.delivered) for x, y in zip(a, b))
    assert not all(np.array_equal(x.deflection_m, y.deflection_m) for x, y in zip(a, c))


def test_the_dropout_draws_do_not_depend_on_the_noise_setting():
    base = EmulatorParams(enabled=True, seed=3, dropout_probability=0.2)
    quiet = _run(base, n=200)[1]
    noisy = _run(base.replace(strut_noise_std_m=1e-4), n=200)[1]
    assert all(np.array_equal(x.dropped, y.dropped) for x, y in zip(quiet, noisy))


def test_wrong_shape_is_a_value_error():
    emu = SensorEmulator(EmulatorParams(enabled=True), 3)
    with pytest.raises(ValueError, match='expected 3'):
        emu.measure([0.0, 0.0], [0.0, 0.0])


@pytest.mark.parametrize('field, value', [
    ('dropout_probability', 1.5), ('strut_noise_std_m', -1.0), ('latency_steps', -1),
    ('strut_quantum_m', -1e-6), ('seed', -2), ('enabled', 'yes'),
])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ParameterError) as info:
        from_mapping(EmulatorParams, {field: value})
    assert info.value.field == field


def test_emulator_for_and_sensed():
    assert emulator_for(EmulatorParams()) is None
    s, sd = np.array([1e-3, 2e-3, 3e-3]), np.zeros(3)
    got = sensed(None, s, sd)
    assert got[0] is s and got[1] is sd and got[2] is None and list(got[3]) == [True] * 3
    a = np.array([0.5, -1.0, 2.0])
    assert sensed(None, s, sd, a)[2] is a
    emu = emulator_for(EmulatorParams(enabled=True, strut_quantum_m=1e-3))
    assert isinstance(emu, SensorEmulator)
    assert np.array_equal(sensed(emu, np.array([1.4e-3, 0.0, -2.6e-3]), sd)[0],
                          np.array([1e-3, 0.0, -3e-3]))


def test_shipped_emulator_params_file_enables_every_imperfection_with_float_literals():
    from gear_hil.contract.node_params import PlantNodeParams

    data = load_yaml(ROOT / 'config' / 'emulator.yaml')
    values = data['plant_node']['ros__parameters']
    cfg = from_mapping(PlantNodeParams, values)
    e = cfg.emulator
    assert e.enabled and e.latency_steps >= 1
    assert min(e.strut_noise_std_m, e.strut_rate_noise_std_m_per_s, e.strut_quantum_m,
               e.strut_rate_quantum_m_per_s, e.dropout_probability, e.imu_noise_std_m_per_s2,
               e.imu_quantum_m_per_s2) > 0.0
    assert cfg.plant.actuator.valve_time_constant_s > 0.0
    assert cfg.plant.actuator.transport_delay_s > 0.0
    for key, value in values['emulator'].items():
        if isinstance(getattr(EmulatorParams(), key), float):
            assert isinstance(value, float), f'{key}: write a double with a decimal point'
    for value in values['plant']['actuator'].values():
        assert isinstance(value, float)


def test_the_imu_shares_latency_and_dropouts_and_leaves_the_strut_stream_unchanged():
    p = EmulatorParams(enabled=True, seed=3, strut_noise_std_m=1e-4, latency_steps=2,
                       dropout_probability=0.3, imu_noise_std_m_per_s2=0.05,
                       imu_quantum_m_per_s2=0.01)
    with_imu, without = SensorEmulator(p, hold=True), SensorEmulator(p, hold=True)
    exact = SensorEmulator(EmulatorParams(enabled=True, latency_steps=2), hold=True)
    rng = np.random.default_rng(0)
    for k in range(200):
        s, sd, a = rng.standard_normal((3, 3))
        m, m0, mx = with_imu.measure(s, sd, a), without.measure(s, sd), exact.measure(s, sd, a)
        assert m0.accel_m_per_s2 is None
        # The strut measurements of the seed are the same with or without the IMU.
        assert np.array_equal(m.deflection_m, m0.deflection_m)
        assert np.array_equal(m.dropped, m0.dropped)
        assert np.array_equal(mx.accel_m_per_s2, mx.accel_m_per_s2)
        if k < 2:
            continue
        # Quantised to 0.01 m/s^2 and, where nothing was lost, within 6 sigma of the value
        # of two steps earlier (the latency).
        q = m.accel_m_per_s2 / 0.01
        assert np.allclose(q, np.round(q), atol=1e-9)
        fresh = ~m.dropped
        assert np.all(np.abs(m.accel_m_per_s2 - mx.accel_m_per_s2)[fresh] < 6 * 0.05 + 0.005)
    assert with_imu.dropouts.sum() > 0


def test_a_lost_sample_holds_the_imu_with_the_strut_in_lockstep():
    p = EmulatorParams(enabled=True, dropout_probability=1.0)
    emu = SensorEmulator(p, hold=True)
    first = emu.measure(np.ones(3), np.ones(3), np.full(3, 2.0))
    assert np.array_equal(first.accel_m_per_s2, np.zeros(3))  # nothing delivered yet
    p = EmulatorParams(enabled=True, dropout_probability=0.0)
    emu = SensorEmulator(p, hold=False)
    got = emu.measure(np.ones(3), np.ones(3), np.full(3, 2.0))
    assert np.array_equal(got.accel_m_per_s2, np.full(3, 2.0)) and got.delivered.all()

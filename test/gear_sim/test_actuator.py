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

"""Tests of gear_sim.actuator: force law, travel limit, lag and transport delay."""

import math

from gear_sim.actuator import ServoValve
from gear_sim.params import ActuatorParams
import numpy as np
import pytest

DT = 0.001


def test_force_is_sign_k_l_abs_l_and_limited():
    p = ActuatorParams()
    v = ServoValve(p, DT)
    k = p.force_per_spool_squared_n_per_m2
    cmd = np.array([0.5e-3, -0.25e-3, 0.0])
    np.testing.assert_allclose(v.force(cmd), -k * cmd * np.abs(cmd), rtol=1e-14)
    q = v.force(np.array([5e-3, -5e-3, 1e-3]))
    np.testing.assert_allclose(np.abs(q), p.max_force_n, rtol=1e-12)
    assert q[0] < 0 < q[1]


def test_reversed_porting_flips_the_force():
    a = ServoValve(ActuatorParams(), DT).force(np.full(3, 1e-4))
    b = ServoValve(ActuatorParams(force_sign=1.0), DT).force(np.full(3, 1e-4))
    np.testing.assert_allclose(a, -b)


def test_transport_delay_in_whole_steps():
    v = ServoValve(ActuatorParams(transport_delay_s=0.0031), DT)
    assert v.delay_steps == 3
    out = [v.force(np.full(3, 1e-3 * (k + 1) / 10)) for k in range(6)]
    assert all(np.all(o == 0.0) for o in out[:3])
    np.testing.assert_allclose(out[3], ServoValve(ActuatorParams(), DT).force(np.full(3, 1e-4)))


def test_lag_uses_the_exact_step_mean_of_a_first_order_spool():
    tau = 0.005
    p = ActuatorParams(valve_time_constant_s=tau)
    v = ServoValve(p, DT)
    k = p.force_per_spool_squared_n_per_m2
    c = 0.8e-3
    for n in range(5):
        # Spool from rest under a step command: l(t) = c (1 - exp(-t / tau)).
        t0, t1 = n * DT, (n + 1) * DT
        mean = c * (1.0 - tau / DT * (math.exp(-t0 / tau) - math.exp(-t1 / tau)))
        np.testing.assert_allclose(v.force(np.full(3, c)), -k * mean * mean, rtol=1e-12)
    assert v.spool_m[0] == pytest.approx(c * (1.0 - math.exp(-5 * DT / tau)), rel=1e-12)


def test_tiny_lag_tends_to_the_ideal_valve():
    ideal = ServoValve(ActuatorParams(), DT).force(np.full(3, 1e-3))
    lagged = ServoValve(ActuatorParams(valve_time_constant_s=1e-7), DT).force(np.full(3, 1e-3))
    np.testing.assert_allclose(lagged, ideal, rtol=1e-3)


def test_reset_returns_to_neutral():
    v = ServoValve(ActuatorParams(valve_time_constant_s=0.01, transport_delay_s=0.002), DT)
    for _ in range(5):
        v.force(np.full(3, 1e-3))
    v.reset()
    assert np.all(v.force(np.full(3, 1e-3)) == 0.0)


def test_bad_dt():
    with pytest.raises(ValueError, match='dt_s'):
        ServoValve(ActuatorParams(), 0.0)


@pytest.mark.parametrize('tau, delay', [(0.0, 0.0), (0.004, 0.0), (0.0, 0.003), (0.004, 0.003)])
def test_force_into_out_equals_a_new_array_and_the_documented_steps(tau, delay):
    p = ActuatorParams(valve_time_constant_s=tau, transport_delay_s=delay)
    v, twin = ServoValve(p, DT, (2, 3)), ServoValve(p, DT, (2, 3))
    n_delay = int(round(delay / DT))
    lag = math.exp(-DT / tau) if tau else 0.0
    mean_w = tau / DT * (1.0 - lag) if tau else 0.0
    gain = p.force_sign * p.force_per_spool_squared_n_per_m2
    rng = np.random.default_rng(9)
    cmds = rng.normal(0.0, 1e-3, (40, 2, 3))  # often beyond the 1 mm travel limit
    spool = np.zeros((2, 3))
    out = np.empty((2, 3))
    for k, cmd in enumerate(cmds):
        q = v.force(cmd, out=out)
        assert q is out
        # The documented order, written out: limit, delay, lag (step mean), K l |l|.
        held = np.clip(cmds[k - n_delay], -1e-3, 1e-3) if k >= n_delay else np.zeros((2, 3))
        offset = spool - held
        mean = held + mean_w * offset
        spool = held + lag * offset
        assert np.array_equal(q, gain * mean * np.abs(mean))
        assert np.array_equal(twin.force(cmd), q)
        assert np.array_equal(v.spool_m, spool)

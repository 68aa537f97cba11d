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

"""Tests of gear_sim.plant: exact ZOH stepping, outputs, batches."""

from gear_sim.model import (damping_matrix, force_vector, geometry_matrix, mass_matrix,
                            state_space, stiffness_matrix)
from gear_sim.params import PlantParams
from gear_sim.plant import AirframePlant, discretise, OUTPUTS, ROW
import numpy as np
import pytest
from scipy.integrate import solve_ivp

P = PlantParams()


def test_zoh_matches_a_fine_step_reference_integrator():
    # (c) Random held inputs, integrated by DOP853 with tight tolerances inside each hold
    # interval; the matrix-exponential step must land on the same states.
    dt, n = 0.002, 60
    rng = np.random.default_rng(1)
    inputs = np.hstack([rng.normal(0, 0.01, (n, 3)), rng.normal(0, 0.1, (n, 3)),
                        rng.normal(0, 5e3, (n, 3))])
    ss = state_space(P.airframe)
    dm = discretise(ss, dt)
    x_zoh = np.zeros(12)
    x_ref = np.zeros(12)
    for k in range(n):
        w = inputs[k]
        sol = solve_ivp(lambda t, x: ss.a @ x + ss.b @ w, (0.0, dt), x_ref, method='DOP853',
                        rtol=1e-12, atol=1e-15)
        x_ref = sol.y[:, -1]
        x_zoh = dm.ad @ x_zoh + dm.bd @ w
        scale = np.abs(x_ref).max()
        np.testing.assert_allclose(x_zoh, x_ref, rtol=0, atol=1e-8 * scale)
    assert np.abs(x_ref).max() > 0


def test_plant_step_is_the_discrete_model_and_records_the_sample_at_tk():
    plant = AirframePlant(P, 0.001)
    dm = plant.model
    rng = np.random.default_rng(2)
    x = np.zeros(12)
    rec = np.empty(ROW)
    for k in range(20):
        cmd, ug, ugd = rng.normal(0, 5e-4, 3), rng.normal(0, 0.01, 3), rng.normal(0, 0.1, 3)
        q = (plant.valves.gain_n_per_m2 * np.clip(cmd, -1e-3, 1e-3)
             * np.abs(np.clip(cmd, -1e-3, 1e-3)))
        plant.step(cmd, ug, ugd, record=rec)
        np.testing.assert_allclose(rec[:12], x, atol=1e-15)
        np.testing.assert_allclose(rec[12:], np.concatenate([ug, ugd, q]), rtol=1e-14)
        x = dm.ad @ x + dm.bd @ np.concatenate([ug, ugd, q])
        np.testing.assert_allclose(plant.state, x, rtol=1e-12, atol=1e-18)
    assert plant.time_s == pytest.approx(0.02)


def test_outputs_are_the_equations_of_motion():
    af = P.airframe
    plant = AirframePlant(P, 0.001)
    rng = np.random.default_rng(3)
    row = rng.normal(size=ROW)
    q, qd, ug, ugd, f = row[:6], row[6:12], row[12:15], row[15:18], row[18:21]
    sig = plant.outputs(row)
    qdd = np.linalg.solve(mass_matrix(af), force_vector(af, ug, ugd, f)
                          - damping_matrix(af) @ qd - stiffness_matrix(af) @ q)
    assert sig['bounce_accel_m_per_s2'] == pytest.approx(qdd[0], rel=1e-12)
    assert sig['pitch_accel_rad_per_s2'] == pytest.approx(qdd[1], rel=1e-12)
    assert sig['roll_accel_rad_per_s2'] == pytest.approx(qdd[2], rel=1e-12)
    assert sig['left_main_unsprung_accel_m_per_s2'] == pytest.approx(qdd[4], rel=1e-12)
    s, sd = plant._g @ q, plant._g @ qd
    assert sig['right_main_strut_m'] == pytest.approx(s[2], rel=1e-12)
    assert sig['nose_strut_rate_m_per_s'] == pytest.approx(sd[0], rel=1e-12)
    kt, ct = 1.59e6, 4066.0
    assert sig['nose_tyre_force_n'] == pytest.approx(kt * (ug[0] - q[3]) + ct * (ugd[0] - qd[3]))
    assert sig['left_main_active_force_n'] == pytest.approx(f[1])
    assert sig['bounce_m'] == q[0] and sig['roll_velocity_rad_per_s'] == qd[2]
    with pytest.raises(KeyError, match='unknown signal'):
        sig['nope']
    with pytest.raises(ValueError, match='columns'):
        plant.outputs(np.zeros(5))
    assert len(set(OUTPUTS)) == len(OUTPUTS)


def test_strut_sample_is_g_times_state():
    plant = AirframePlant(P, 0.001)
    state = np.random.default_rng(4).normal(size=12)
    plant.reset(state)
    s, sd = plant.strut()
    np.testing.assert_allclose(s, plant._g @ state[:6])
    np.testing.assert_allclose(sd, plant._g @ state[6:])


def test_batch_equals_separate_runs():
    rng = np.random.default_rng(5)
    batch = AirframePlant(P, 0.001, batch=4)
    singles = [AirframePlant(P, 0.001) for _ in range(4)]
    for _ in range(50):
        cmd, ug, ugd = (rng.normal(0, 5e-4, (4, 3)), rng.normal(0, .01, (4, 3)),
                        rng.normal(0, .1, (4, 3)))
        batch.step(cmd, ug, ugd)
        for i, s in enumerate(singles):
            s.step(cmd[i], ug[i], ugd[i])
    np.testing.assert_allclose(batch.state, np.stack([s.state for s in singles]), rtol=1e-13)


def test_divergence_is_reported():
    from gear_sim.errors import UnstableError
    plant = AirframePlant(P, 0.001)
    plant.reset(np.full(12, np.nan))
    with pytest.raises(UnstableError, match='diverged'):
        for _ in range(1100):
            plant.step(np.zeros(3), np.zeros(3), np.zeros(3))


@pytest.mark.parametrize('dt', [0.0, -1e-3, float('nan')])
def test_bad_dt(dt):
    with pytest.raises(ValueError, match='dt_s'):
        AirframePlant(P, dt)


def test_strut_deflection_is_the_strut_sample():
    plant = AirframePlant(P, 0.001, batch=3)
    plant.reset(np.random.default_rng(6).normal(size=(3, 12)))
    s = plant.strut_deflection()
    assert np.array_equal(s, plant.strut()[0])
    s[...] = 99.0  # a new array, not a view of the state
    assert np.array_equal(plant.strut_deflection(), plant.strut()[0])


def test_batch_step_records_the_active_force():
    rng = np.random.default_rng(7)
    plant = AirframePlant(P, 0.001, batch=4)
    rec = np.empty((4, ROW))
    for _ in range(5):
        cmd = rng.normal(0, 5e-4, (4, 3))
        plant.step(cmd, np.zeros((4, 3)), np.zeros((4, 3)), record=rec)
        k = plant.valves.gain_n_per_m2
        np.testing.assert_array_equal(rec[:, -3:], k * np.clip(cmd, -1e-3, 1e-3)
                                      * np.abs(np.clip(cmd, -1e-3, 1e-3)))


def test_attachment_accel_is_the_fuselage_acceleration_at_each_gear():
    # From the equations of motion: qddot = A x + B w with x_k and the force held over the
    # previous step; the attachment points move with G's fuselage columns (no tyre input
    # reaches the fuselage, so the runway rows of w do not matter).
    rng = np.random.default_rng(8)
    plant = AirframePlant(P, 0.001)
    for _ in range(20):
        cmd = rng.normal(0, 5e-4, 3)
        plant.step(cmd, rng.normal(0, .01, 3), rng.normal(0, .1, 3))
    ss = state_space(P.airframe)
    force = plant.active_force()
    w = np.concatenate([np.zeros(6), force])
    qddot = ss.a[6:9] @ plant.state + ss.b[6:9] @ w
    g = geometry_matrix(P.airframe)[:, :3]
    np.testing.assert_allclose(plant.attachment_accel(), g @ qddot, rtol=1e-12)
    # It is the derivative of the attachment velocity: with the same command held on, the
    # velocity change over a short step (10 us: the main struts' cs/m is 2400 1/s) is the
    # trapezoid of the accelerations.
    fine = AirframePlant(P, 1e-5)
    fine.reset(plant.state)
    fine.step(cmd, 0.0, 0.0)
    v0, a0 = g @ fine.state[6:9], fine.attachment_accel()
    fine.step(cmd, 0.0, 0.0)
    v1, a1 = g @ fine.state[6:9], fine.attachment_accel()
    np.testing.assert_allclose(v1 - v0, 0.5e-5 * (a0 + a1), rtol=1e-4)


def test_active_force_is_the_force_held_over_the_last_step():
    plant = AirframePlant(P, 0.001, batch=2)
    assert np.array_equal(plant.active_force(), np.zeros((2, 3)))
    cmd = np.array([[1e-4, -2e-4, 5e-4], [0.0, 1e-3, -1e-3]])
    plant.step(cmd, np.zeros((2, 3)), np.zeros((2, 3)))
    k = P.actuator.force_sign * P.actuator.force_per_spool_squared_n_per_m2
    np.testing.assert_allclose(plant.active_force(), k * cmd * np.abs(cmd), rtol=1e-14)
    plant.active_force()[...] = 1.0   # a copy
    assert not np.any(plant.active_force() == 1.0)

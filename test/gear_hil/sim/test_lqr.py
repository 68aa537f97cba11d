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

"""The centralised LQG law against theory: Riccati, separation, linear runs, its loader."""

import json

from gear_control.errors import LawError, MeasurementError
from gear_control.law import StrutSample
from gear_control.laws import LawSetup, load_law
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.base.steps import step_time_ns
from gear_hil.cli.main import main
from gear_hil.sim.lqr import design, Lqr, LqrParams, N_EST, relative_coordinates
from gear_hil.sim.simulate import SimConfig, simulate
from gear_hil.sim.stability import law_stability, loop_matrix
from gear_sim import ActuatorParams, AirframePlant, discretise, PlantParams, state_space
from gear_sim.model import N_STATE
from gear_sim.plant import output_matrix
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

DT = 0.001
P = PlantParams()
LAGGED = PlantParams(actuator=ActuatorParams(valve_time_constant_s=0.01))


def _matched(found, expected):
    """Return the largest distance of the best pairing of ``expected`` within ``found``."""
    cost = np.abs(np.asarray(expected)[:, None] - np.asarray(found)[None, :])
    rows, cols = linear_sum_assignment(cost)
    return cost[rows, cols].max(), np.delete(np.asarray(found), cols)


def test_the_gain_is_the_riccati_optimum_and_stabilises_the_design_model():
    d = design(LqrParams(valve_time_constant_s=0.01), DT)
    assert d.lagged and d.gain.shape == (3, N_EST + 3)
    # K is optimal: any perturbation of it raises the closed loop's cost from e0 (Lyapunov).
    assert np.abs(d.regulator_poles()).max() < 1.0
    assert np.abs(d.estimator_poles()).max() < 1.0
    rng = np.random.default_rng(0)
    e0 = np.zeros(d.a.shape[0])
    e0[0], e0[1], e0[2] = 0.01, 0.001, 0.001

    def cost(k):
        # sum_j (Acl^T)^j Q Acl^j by doubling, 2^17 steps (the slowest pole decays in 1e3)
        acl, total = d.a - d.b @ k, _stage_cost(d, k)
        for _ in range(17):
            total = total + acl.T @ total @ acl
            acl = acl @ acl
        return e0 @ total @ e0
    best = cost(d.gain)
    for _ in range(5):
        assert cost(d.gain * (1.0 + 0.01 * rng.standard_normal(d.gain.shape))) > best


def _stage_cost(d, k):
    """Rebuild the design's stage cost for the feedback Q* = -K [e, z] (as design() does)."""
    p = LqrParams(valve_time_constant_s=0.01)
    y = output_matrix(P)
    n = d.a.shape[0]
    mu = d.mean_weight
    force_x = np.zeros((3, n))
    force_x[:, N_EST:] = mu * np.eye(3)
    force = force_x - (1.0 - mu) * k  # Q_k as a function of [e, z]
    s_mat, _ = relative_coordinates(P)
    acc = np.zeros((3, n))
    acc[:, :N_STATE] = y[12:15, :N_STATE] @ np.linalg.inv(s_mat)  # of e = [s, d, q_dot]
    acc = acc + y[12:15, N_STATE + 6:] @ force
    travel = np.zeros((3, n))
    travel[:, :3] = np.eye(3)
    scales = np.array([p.bounce_accel_scale_m_per_s2, p.pitch_accel_scale_rad_per_s2,
                       p.roll_accel_scale_rad_per_s2])
    rows = np.vstack([acc / scales[:, None], travel / p.travel_scale_m,
                      force / (p.force_scale_fraction * p.valve.max_force_n)])
    return rows.T @ rows


@pytest.mark.parametrize('plant, params', [
    (P, {}), (P, {'use_imu': True}),
    (LAGGED, {'valve_time_constant_s': 0.01}),
    (LAGGED, {'valve_time_constant_s': 0.01, 'use_imu': True})])
def test_the_loop_is_the_regulator_and_the_estimator_separately(plant, params):
    # Separation: unsaturated, with the design's valve (lag included), the closed loop's
    # poles are the LQR's on [e, z] and the Kalman filter's, eig((I - L C) A); the held
    # force and the demand the law remembers add only poles at 0. That is the LQG without
    # the velocity pseudo-measurement (a measurement of 0, not of the plant, it couples
    # the two; here made ineffective by a huge standard deviation) and gain margin m = 1.
    law = Lqr(LqrParams(velocity_prior_m_per_s=1.0e6, gain_margin=1.0, **params), DT)
    f = loop_matrix(plant, law.linear_state_space(), DT, 1.0)
    found = np.linalg.eigvals(f)
    expected = np.concatenate([law.design.regulator_poles(), law.design.estimator_poles()])
    assert found.size == expected.size + (6 if law.design.lagged else 3)
    worst, rest = _matched(found, expected)
    assert worst < 1e-4  # clustered poles near 1 (estimator) move by ~1e-5 in eig()
    assert np.abs(rest).max() < 1e-3  # zeros (a defective zero splits at the 1e-4 level)
    # and the run's check reports the same loop at full gain
    loop = law_stability(plant, LawSetup(load_law('lqr'), law.params), None, DT)
    assert loop.stable
    assert loop.spectral_radius[-1] == pytest.approx(np.abs(found).max(), rel=1e-12)


def test_a_design_lag_without_one_in_the_plant_is_unstable_and_a_shorter_one_is_not():
    # The law then expects less of its demand to act at once than does, and over-drives.
    setup = LawSetup(load_law('lqr'), LqrParams(valve_time_constant_s=0.01))
    assert not law_stability(P, setup, None, DT).stable
    assert law_stability(LAGGED, setup, None, DT).stable
    longer = PlantParams(actuator=ActuatorParams(valve_time_constant_s=0.02))
    for plant in (LAGGED, longer):
        assert law_stability(plant, LawSetup(load_law('lqr'), LqrParams()), None, DT).stable


def test_update_is_its_linear_state_space_on_any_unsaturated_samples():
    law = Lqr(LqrParams(valve_time_constant_s=0.004, use_imu=True), DT, batch=2)
    lin = law.linear_state_space()
    rng = np.random.default_rng(1)
    xi = np.zeros((2, lin.a.shape[0]))
    for k in range(50):
        y = 1e-4 * rng.standard_normal((2, 4, 3))
        y[:, 2] *= 1e4  # forces, N
        sample = StrutSample(step_time_ns(k, DT), *y.transpose(1, 0, 2))
        out = law.update(sample)
        vec = np.concatenate([y[:, j] for j in range(4)], axis=-1)  # (signal, gear) order
        demand = xi @ lin.c.T + vec @ lin.d.T
        xi = xi @ lin.a.T + vec @ lin.b.T
        np.testing.assert_allclose(law.terms()['force_demand_n'], demand, rtol=1e-10,
                                   atol=1e-9)
        assert np.all(law.terms()['saturated'] == 0.0)
        np.testing.assert_allclose(out, law.params.valve.spool_for(demand), rtol=1e-10)


def test_the_runway_elevation_drops_out_of_the_relative_coordinates():
    # Held over a step, a runway elevation leaves the airframe at rest on it: in
    # e = S x - J ug the exact ZOH model has the runway rate as its only runway input.
    dm = discretise(state_space(P.airframe), DT)
    s_mat, j_mat = relative_coordinates(P)
    rest = np.linalg.solve(s_mat, j_mat)  # x of e = 0 on a runway ug: wheels and struts at rest
    np.testing.assert_allclose(dm.ad @ rest + dm.bd[:, 0:3], rest, atol=1e-12)
    d = design(LqrParams(), DT)
    np.testing.assert_allclose(d.a_est, s_mat @ dm.ad @ np.linalg.inv(s_mat), atol=1e-12)
    np.testing.assert_allclose(d.w_est, s_mat @ dm.bd[:, 3:6] - DT * j_mat, atol=1e-15)


def test_the_imu_is_a_linear_function_of_the_strut_sample_in_the_model():
    # The fuselage moves only under the strut forces ks s + cs s_dot + Q: in the law's
    # noiseless model the attachment accelerations add nothing to s, s_dot and Q.
    d = design(LqrParams(use_imu=True), DT)
    strut, accel = d.c_meas[:6], d.c_meas[6:9]
    coef, *_ = np.linalg.lstsq(strut.T, accel.T, rcond=None)
    np.testing.assert_allclose(coef.T @ strut, accel, atol=1e-9 * np.abs(accel).max())


@pytest.mark.parametrize('transport_delay_s', [0.0, 0.002])
def test_the_real_law_on_the_plant_is_the_loop_matrix(transport_delay_s):
    # No valve lag and unsaturated: the valve inversion makes the real loop linear.
    plant_p = PlantParams(actuator=ActuatorParams(transport_delay_s=transport_delay_s))
    law = Lqr(LqrParams(), DT)
    f = loop_matrix(plant_p, law.linear_state_space(), DT,
                    plant_p.actuator.force_per_spool_squared_n_per_m2
                    / law.params.valve.gain_n_per_m2)
    plant = AirframePlant(plant_p, DT)
    x = np.zeros(12)
    x[0], x[1], x[2] = 1e-4, 1e-5, 1e-5
    plant.reset(x)
    z = np.zeros(f.shape[0])
    z[:12] = x
    by_hand, by_matrix, cmds = [], [], []
    for k in range(8000):
        s, sd = plant.strut()
        cmd = law.update(StrutSample(step_time_ns(k, DT), s, sd, plant.active_force()))
        plant.step(cmd, np.zeros(3), np.zeros(3))
        z = f @ z
        by_hand.append(plant.state)
        by_matrix.append(z[:12])
        cmds.append(cmd)
    by_hand = np.array(by_hand)
    assert np.abs(cmds).max() < 0.5 * plant_p.actuator.spool_limit_m  # never saturated
    assert np.abs(by_hand[-1]).max() < 0.5 * np.abs(x).max()  # it regulates (slowly: 2.5 s)
    np.testing.assert_allclose(np.array(by_matrix), by_hand, rtol=0,
                               atol=1e-9 * np.abs(by_hand).max())


def test_a_small_runway_run_is_the_linear_closed_loop_driven_by_the_runway():
    # simulate() with the law on a runway small enough to stay unsaturated equals the loop
    # matrix driven by the same runway (the plant's runway columns), step by step.
    cfg = from_mapping(SimConfig, {'mode': 'active', 'duration_s': 3.0, 'settle_s': 1.0,
                                   'runway': {'grade': 'custom', 'sigma_m': 1e-4, 'seed': 4}})
    setup = LawSetup(load_law('lqr'), LqrParams())
    res = simulate(cfg, keep=True, law=setup)
    assert np.abs(res.valve_command_m).max() < 0.5 * P.actuator.spool_limit_m
    law = Lqr(LqrParams(), DT)
    ratio = P.actuator.force_per_spool_squared_n_per_m2 / law.params.valve.gain_n_per_m2
    f = loop_matrix(P, law.linear_state_space(), DT, ratio)
    runway = np.zeros((f.shape[0], 6))
    runway[:N_STATE] = discretise(state_space(P.airframe), DT).bd[:, :6]
    z = np.zeros(f.shape[0])
    states = []
    for row in res.rows:
        states.append(z[:N_STATE])
        z = f @ z + runway @ row[N_STATE:N_STATE + 6]
    states = np.array(states)
    np.testing.assert_allclose(states, res.rows[:, :N_STATE], rtol=0,
                               atol=1e-8 * np.abs(states).max())


def test_it_lowers_bounce_pitch_and_roll_on_a_rough_runway():
    cfg = from_mapping(SimConfig, {'mode': 'passive', 'duration_s': 6.0, 'settle_s': 2.0})
    passive = simulate(cfg, batch=2).rms(reduce=None)
    active = simulate(cfg.replace(mode='active'), batch=2,
                      law=LawSetup(load_law('lqr'), LqrParams())).rms(reduce=None)
    for key in ('bounce_accel', 'pitch_accel', 'roll_accel'):
        assert np.all(active[key] < 0.9 * passive[key]), key


def test_a_batch_is_its_runs_stepped_one_by_one():
    rng = np.random.default_rng(2)
    bank = Lqr(LqrParams(use_imu=True), DT, batch=3)
    one = [Lqr(LqrParams(use_imu=True), DT) for _ in range(3)]
    for k in range(20):
        y = 1e-3 * rng.standard_normal((4, 3, 3))
        out = bank.update(StrutSample(k, *y))
        for r in range(3):
            np.testing.assert_allclose(out[r], one[r].update(StrutSample(k, *y[:, r])),
                                       rtol=1e-12, atol=0)
    bank.reset()
    assert np.all(bank.terms()['force_demand_n'] == 0.0)


def test_samples_it_refuses():
    law = Lqr(LqrParams(use_imu=True), DT)
    ok = np.zeros(3)
    with pytest.raises(MeasurementError, match='uses the IMU'):
        law.update(StrutSample(0, ok, ok, ok))  # attachment acceleration NaN
    with pytest.raises(MeasurementError, match='stroke_m must be finite'):
        law.update(StrutSample(0, np.array([0.0, np.nan, 0.0]), ok, ok, ok))
    with pytest.raises(ValueError, match='shape'):
        law.update(StrutSample(0, np.zeros(2), ok, ok, ok))
    with pytest.raises(ParameterError):
        Lqr(LqrParams(), 0.0)


def test_the_loader_runs_it_as_one_centralised_law():
    spec = load_law('lqr')
    assert spec.centralised and spec.params_type is LqrParams
    assert spec.params() == LqrParams()
    assert spec.params({'use_imu': True, 'valve': {'spool_limit_m': 0.002}}).use_imu
    assert spec.sections[0] == 'bounce_accel_scale_m_per_s2'
    assert spec.needs_imu(spec.params({'use_imu': True}), DT)
    assert not spec.needs_imu(spec.params(), DT)
    with pytest.raises(ParameterError, match='centralised'):
        spec.params({'all_gears': {'use_imu': True}})
    with pytest.raises(ParameterError, match='centralised'):
        spec.params({'nose': {}})
    for build in (lambda: spec.build(LqrParams(), DT),
                  lambda: spec.construct(LqrParams(), DT, 'nose'),
                  lambda: spec.per_gear(LqrParams())):
        with pytest.raises(LawError, match='centralised: it runs as one law for three gears'):
            build()
    bank = spec.bank(LqrParams(), DT, 4)
    out = bank.update(StrutSample(0, *np.zeros((4, 4, 3))))
    assert out.shape == (4, 3)
    with pytest.raises(LawError, match='per gear, not centralised'):
        load_law('skyhook').central(load_law('skyhook').params(), DT)


def test_simulate_prints_its_stability_and_names_its_parameters(capsys, tmp_path):
    f = tmp_path / 'lqr.yaml'
    f.write_text('use_imu: true\nvalve_time_constant_s: 0.002\n')
    # (a lag of 2 ms in the design, none in the plant: the check finds it unstable)
    assert main(['simulate', '--mode', 'active', '--controller', 'lqr', '--controller-params',
                 str(f), '--duration', '2', '--settle', '0.5', '--json', '--quiet']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['config']['law'] == 'lqr'
    assert doc['config']['law_params']['use_imu'] is True
    assert doc['stability']['checked'] and not doc['stability']['stable']
    assert doc['stability']['law'] == 'lqr'


@pytest.mark.parametrize('argv, needle', [
    (['simulate', '--mode', 'active', '--controller', 'lqr', '--controller-params', 'F'],
     'all_gears: unknown section'),
    (['tune', '--controller', 'lqr', '--controller-params', 'F'],
     'all_gears: unknown section'),  # tuned as one set of parameters, like any lqr run
])
def test_what_the_cli_refuses_is_one_line(capsys, tmp_path, argv, needle):
    f = tmp_path / 'per-gear.yaml'
    f.write_text('all_gears:\n  use_imu: true\n')
    assert main([str(f) if a == 'F' else a for a in argv]) == 2
    out, err = capsys.readouterr()
    assert out == '' and err.count('\n') == 1 and needle in err, err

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

"""The Ziegler-Nichols ultimate-gain procedure: proven on a known plant, then on the model.

On G(s) = 1/(s+1)^3 (kcr = 8, wcr = sqrt(3) exactly) both the simulated experiment and the
eigenvalue crossing find kcr and Tcr. On the airframe the simulated ultimate gain is
compared with the describing-function prediction at the amplitude the simulation measured:
within 15 % at dt = 1 ms, where the oscillation has only 3-4 samples per cycle (a sampled
square law is not a sinusoid through the describing function), and within 4 % when a
transport delay slows the oscillation to about 15 samples per cycle.
"""

import math

from gear_control import PidGains
from gear_control.params import MAIN_GAINS, NOSE_GAINS
from gear_hil.base.errors import GearHilError, ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.sim.tuning import (describing_function_n_per_m, linear_crossing,
                                 linear_ultimate_gain, measure_oscillation, p_loop_matrix,
                                 search_ultimate_gain, simulated_ultimate_gain, strut_response,
                                 tune, TuneConfig, TuningError, TuningParams, valve_amplitude_gain,
                                 zn_implied, zn_table)
from gear_sim import (ActuatorParams, discretise, geometry_matrix, PlantParams, ServoValve,
                      state_space)
import numpy as np
import pytest
from scipy import integrate, signal

CFG = TuneConfig()
K = CFG.plant.actuator.force_per_spool_squared_n_per_m2
L = CFG.plant.actuator.spool_limit_m


# ------------------------------------------------------------------ ZN rules


def test_zn_rules_are_the_classic_table():
    t = zn_table(10.0, 2.0)
    assert (t.p.kp, t.p.ki_per_s, t.p.kd_s) == (5.0, 0.0, 0.0)
    assert t.pi.kp == pytest.approx(4.5) and t.pi.ki_per_s == pytest.approx(4.5 / (2.0 / 1.2))
    assert t.pi.kd_s == 0.0
    # PID: kp = 0.6 kcr, Ti = Tcr / 2, Td = Tcr / 8; ki = kp / Ti, kd = kp Td.
    assert t.pid.kp == pytest.approx(6.0)
    assert t.pid.ki_per_s == pytest.approx(6.0 / 1.0)
    assert t.pid.kd_s == pytest.approx(6.0 * 0.25)
    back = zn_implied(t.pid)
    assert back.kcr == pytest.approx(10.0)
    assert back.tcr_from_ki_s == pytest.approx(2.0) and back.tcr_from_kd_s == pytest.approx(2.0)
    with pytest.raises(ValueError):
        zn_table(0.0, 1.0)
    with pytest.raises(ValueError):
        zn_table(1.0, math.inf)


def test_the_paper_gains_as_zn_results():
    nose, main = zn_implied(NOSE_GAINS), zn_implied(MAIN_GAINS)
    # Nose: consistent with one (kcr, Tcr): Ti = 4 Td, Tcr = 0.2 s.
    assert nose.kcr == pytest.approx(0.1 / 0.6)
    assert nose.tcr_from_ki_s == pytest.approx(0.2) and nose.tcr_from_kd_s == pytest.approx(0.2)
    # Mains: Tcr 6.3 ms from ki but 0.13 ms from kd, a factor 47 apart.
    assert main.kcr == pytest.approx(1.0)
    assert main.tcr_from_ki_s == pytest.approx(2 * 0.6 / 190)
    assert main.tcr_from_kd_s == pytest.approx(8e-5 / 0.6)
    assert main.tcr_from_ki_s / main.tcr_from_kd_s == pytest.approx(47.4, rel=1e-3)


# ------------------------------------------------------------------ the valve


@pytest.mark.parametrize('amp', [0.2e-3, 1e-3, 1.075e-3, 2e-3, 10e-3])
def test_describing_function_is_the_fundamental_of_the_clipped_square_law(amp):
    def q(x):
        c = np.clip(x, -L, L)
        return K * c * abs(c)

    ref = integrate.quad(lambda th: q(amp * math.sin(th)) * math.sin(th), 0.0, 2 * math.pi,
                         points=[math.asin(min(1.0, L / amp))], limit=200)[0] / (math.pi * amp)
    assert float(describing_function_n_per_m(K, L, amp)) == pytest.approx(ref, rel=1e-9)


def test_describing_function_peaks_just_above_full_travel():
    a = np.linspace(0.5, 3.0, 25001) * L
    n = describing_function_n_per_m(K, L, a)
    i = int(np.argmax(n))
    assert a[i] / L == pytest.approx(1.075, abs=0.002)
    assert n[i] / (8 * K * L / (3 * math.pi)) == pytest.approx(1.0219, abs=1e-4)
    with pytest.raises(ValueError):
        describing_function_n_per_m(K, L, 0.0)


def test_valve_amplitude_gain_matches_the_stepped_servo_valve():
    # The force law is inverted (l = sign(Q) sqrt(|Q| / K)) to recover the step-mean spool
    # the valve used; its fundamental is compared with the command's.
    dt, tau, f_hz = 1e-3, 0.005, 40.0
    act = ActuatorParams(valve_time_constant_s=tau)
    valve = ServoValve(act, dt, shape=(1,))
    k = np.arange(4000)
    cmd = 0.3e-3 * np.sin(2 * math.pi * f_hz * k * dt)
    q = np.array([valve.force(np.array([c]))[0] for c in cmd])
    spool = -np.sign(q) * np.sqrt(np.abs(q) / act.force_per_spool_squared_n_per_m2)
    tail = slice(1000, 4000)   # 120 whole cycles after the lag's start-up
    phasor = np.exp(-2j * math.pi * f_hz * k[tail] * dt)
    gain = abs(spool[tail] @ phasor) / abs(cmd[tail] @ phasor)
    plant = PlantParams(actuator=act)
    assert valve_amplitude_gain(plant, dt, 2 * math.pi * f_hz) == pytest.approx(gain, rel=1e-6)
    assert valve_amplitude_gain(PlantParams(), dt, 2 * math.pi * f_hz) == 1.0


# ------------------------------------------------------------------ the oscillation test


def _decaying_sine(ratio_per_cycle, period_s=0.05, dt=1e-3, t_end=1.0, amp=1.0):
    t = np.arange(int(round(t_end / dt))) * dt
    sigma = math.log(ratio_per_cycle) / period_s
    return amp * np.exp(sigma * t) * np.sin(2 * math.pi * t / period_s + 0.3)


@pytest.mark.parametrize('ratio,status', [(0.9, 'decaying'), (0.995, 'sustained'),
                                          (1.0, 'sustained'), (1.1, 'growing')])
def test_oscillation_ratio_period_and_status(ratio, status):
    p = TuningParams(highpass_hz=0.0, settle_s=0.2, duration_s=1.0, n_cycles=10)
    osc = measure_oscillation(_decaying_sine(ratio), 1e-3, p)
    assert osc.status == status
    assert osc.ratio_per_cycle == pytest.approx(ratio, rel=2e-3)
    assert osc.period_s == pytest.approx(0.05, rel=1e-3)
    assert osc.at_or_above_critical == (status != 'decaying')


def test_oscillation_high_pass_removes_a_slow_mode_and_floor_rejects_round_off():
    p = TuningParams(settle_s=0.2, duration_s=1.0)       # 10 Hz high-pass
    t = np.arange(1000) * 1e-3
    slow = 50.0 * np.exp(-t / 1.5) * np.cos(2 * math.pi * 1.2 * t)  # 50x the oscillation
    osc = measure_oscillation(slow + _decaying_sine(1.0), 1e-3, p)
    assert osc.status == 'sustained' and osc.period_s == pytest.approx(0.05, rel=2e-3)
    assert measure_oscillation(slow, 1e-3, p).status in ('none', 'decaying')
    tiny = _decaying_sine(1.0, amp=1e-18)
    assert measure_oscillation(tiny, 1e-3, p, floor=1e-12).status == 'decaying'
    assert measure_oscillation(np.zeros(1000), 1e-3, p).status == 'none'
    diverged = np.r_[_decaying_sine(1.5)[:900], np.full(100, np.inf)]
    assert measure_oscillation(diverged, 1e-3, p).status == 'growing'
    with pytest.raises(ValueError):
        measure_oscillation(np.zeros((10, 2)), 1e-3, p)


# ------------------------------------------------------------------ the kp search


def test_search_brackets_then_bisects_to_the_threshold():
    p = TuningParams(kp_min=0.1, kp_max=1e3, bracket_factor=2.0, kp_rel_tol=1e-3)
    seen = []
    s = search_ultimate_gain(lambda kp: kp, lambda kp: kp >= 3.7, p, progress=seen.append)
    assert s.lo < 3.7 <= s.hi and s.hi / s.lo - 1 <= 1e-3 and s.at_hi == s.hi
    assert seen == list(range(1, s.trials + 1))
    with pytest.raises(TuningError, match='already oscillating'):
        search_ultimate_gain(lambda kp: kp, lambda kp: True, p)
    with pytest.raises(TuningError, match='no sustained oscillation'):
        search_ultimate_gain(lambda kp: kp, lambda kp: False, p)


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match='kp_max'):
        TuningParams(kp_min=10.0, kp_max=5.0)
    with pytest.raises(ParameterError, match='settle_s'):
        TuningParams(settle_s=1.0, duration_s=1.0)
    with pytest.raises(ParameterError, match='spool_amplitude_fraction'):
        TuningParams(spool_amplitude_fraction=1.5)
    with pytest.raises(ParameterError, match='highpass_hz'):
        from_mapping(TuneConfig, {'dt_s': 0.01, 'tuning': {'highpass_hz': 60.0}})
    with pytest.raises(ParameterError, match='gear'):
        strut_response(CFG, 'tail', 1.0)
    assert issubclass(TuningError, GearHilError)


# ------------------------------------------------------------------ a known plant


DT3 = 0.005


def _cubic():
    a, b, c, d = signal.tf2ss([1.0], np.poly([-1.0, -1.0, -1.0]))
    ad, bd, cd, _, _ = signal.cont2discrete((a, b, c, d), DT3, method='zoh')
    return ad, bd, cd


CUBIC_P = TuningParams(kp_min=1.0, kp_max=100.0, duration_s=45.0, settle_s=10.0, n_cycles=6,
                       ratio_tol=0.005, kp_rel_tol=0.005, highpass_hz=0.0, floor_fraction=0.0)


def test_the_procedure_finds_kcr_8_and_wcr_sqrt3_on_one_over_s_plus_1_cubed():
    # P control u = kp (0 - y), the loop stepped sample by sample from y(0) = 1.
    ad, bd, cd = _cubic()
    x0 = np.linalg.lstsq(cd, np.ones(1), rcond=None)[0]
    n = int(round(CUBIC_P.duration_s / DT3))

    def trial(kp):
        x, y = x0.copy(), np.empty(n)
        for k in range(n):
            y[k] = (cd @ x)[0]
            x = ad @ x + bd[:, 0] * (-kp * y[k])
        return measure_oscillation(y, DT3, CUBIC_P, floor=1e-6)

    sim = search_ultimate_gain(trial, lambda o: o.at_or_above_critical, CUBIC_P)
    kcr_lin, tcr_lin = linear_crossing(lambda kp: ad - kp * bd @ cd, DT3, CUBIC_P)
    tcr_exact = 2 * math.pi / math.sqrt(3.0)
    # Sampling with a hold at dt = 5 ms costs 0.7 % of kcr; the ratio tolerance 0.4 % more.
    assert kcr_lin == pytest.approx(8.0, rel=0.01)
    assert tcr_lin == pytest.approx(tcr_exact, rel=0.005)
    assert sim.hi == pytest.approx(8.0, rel=0.02)
    assert sim.hi == pytest.approx(kcr_lin, rel=0.01)
    assert sim.at_hi.period_s == pytest.approx(tcr_exact, rel=0.01)
    assert sim.at_hi.status == 'sustained'


# ------------------------------------------------------------------ the airframe


@pytest.fixture(scope='module')
def sim_results():
    return {g: simulated_ultimate_gain(CFG, g) for g in ('nose', 'left_main')}


def test_p_loop_matrix_is_the_plant_with_a_spring_on_one_strut():
    dm = discretise(state_space(CFG.plant.airframe), CFG.dt_s)
    g = np.hstack([geometry_matrix(CFG.plant.airframe), np.zeros((3, 6))])
    kappa = 3e8
    # l = -kp s and Q = force_sign (kappa / kp) l: Q = kappa s (tension for an extended strut).
    by_hand = dm.ad + kappa * np.outer(dm.bd[:, 7], g[1])
    np.testing.assert_allclose(p_loop_matrix(CFG, 'left_main', kappa), by_hand, rtol=0,
                               atol=1e-12 * np.abs(by_hand).max())


def test_the_kick_is_the_stated_spool_amplitude_and_other_gears_stay_passive():
    rec = strut_response(CFG, 'nose', 20.0)
    assert rec[0] == pytest.approx(L / 20.0)
    assert rec.shape == (int(round(CFG.tuning.duration_s / CFG.dt_s)),)


def test_simulated_kcr_is_a_threshold_of_sustained_oscillation(sim_results):
    r = sim_results['left_main']
    tp = CFG.tuning
    below = measure_oscillation(strut_response(CFG, 'left_main', r.bracket[0]), CFG.dt_s, tp,
                                floor=tp.floor_fraction * L / r.bracket[0])
    at = measure_oscillation(strut_response(CFG, 'left_main', r.kcr), CFG.dt_s, tp)
    assert not below.at_or_above_critical
    assert at.status == 'sustained' and abs(at.ratio_per_cycle - 1.0) < tp.ratio_tol
    assert r.bracket[1] / r.bracket[0] - 1 <= tp.kp_rel_tol
    assert r.zn.pid.kp == pytest.approx(0.6 * r.kcr)
    assert r.zn.pid.ki_per_s == pytest.approx(0.6 * r.kcr / (r.tcr_s / 2))


@pytest.mark.parametrize('gear', ['nose', 'left_main'])
def test_simulation_agrees_with_the_describing_function_at_the_measured_amplitude(
        sim_results, gear):
    sim = sim_results[gear]
    lin = linear_ultimate_gain(CFG, gear, sim.spool_amplitude_m)
    # The first sustained oscillation sits near the describing function's peak (1.075 L).
    assert 1.0 < sim.spool_amplitude_m / L < 1.15
    # dt = 1 ms leaves 3-4 samples per cycle: measured +7.6 % (nose), -10.1 % (mains).
    assert sim.kcr == pytest.approx(lin.kcr, rel=0.15)
    assert sim.tcr_s == pytest.approx(lin.tcr_s, rel=0.10)
    # The sampled, saturated oscillation locks to a whole number of steps (4 and 3).
    steps = sim.tcr_s / CFG.dt_s
    assert abs(steps - round(steps)) < 1e-3 and round(steps) == {'nose': 4, 'left_main': 3}[gear]
    # The paper's kp is under 1 % of the ultimate gain of our model.
    paper = {'nose': NOSE_GAINS, 'left_main': MAIN_GAINS}[gear]
    assert paper.kp < 0.01 * sim.kcr


def test_simulation_and_describing_function_agree_closely_with_more_samples_per_cycle():
    # A 3 ms transport delay moves the oscillation to about 65 Hz (15 steps per cycle).
    cfg = from_mapping(TuneConfig, {'plant': {'actuator': {'transport_delay_s': 0.003}}})
    sim = simulated_ultimate_gain(cfg, 'left_main')
    lin = linear_ultimate_gain(cfg, 'left_main', sim.spool_amplitude_m)
    assert 10 < lin.tcr_s / cfg.dt_s < 20
    assert sim.kcr == pytest.approx(lin.kcr, rel=0.04)      # measured -2.5 %
    assert sim.tcr_s == pytest.approx(lin.tcr_s, rel=0.01)  # measured -0.06 %


def test_linear_kcr_scales_as_one_over_amplitude_at_a_fixed_loop_stiffness():
    full = linear_ultimate_gain(CFG, 'left_main')
    half = linear_ultimate_gain(CFG, 'left_main', 0.5 * L)
    assert full.spool_amplitude_m == L
    assert half.kcr == pytest.approx(2.0 * full.kcr, rel=1e-6)
    assert half.loop_stiffness_n_per_m == pytest.approx(full.loop_stiffness_n_per_m, rel=1e-6)
    assert half.tcr_s == pytest.approx(full.tcr_s, rel=1e-6)
    right = linear_ultimate_gain(CFG, 'right_main')
    assert right.kcr == pytest.approx(full.kcr, rel=1e-9)   # a symmetric aircraft


def test_tune_table_and_progress():
    cfg = from_mapping(TuneConfig, {'tuning': {'kp_min': 10.0, 'duration_s': 0.4}})
    calls = []
    table = tune(cfg, ('nose',), progress=lambda d, t: calls.append((d, t)))
    g = table['nose']
    assert g.paper == NOSE_GAINS and g.simulation.method == 'simulation'
    assert g.linear.method == 'linear' and g.linear.spool_amplitude_m == L
    assert calls[-1][0] == calls[-1][1] and all(d <= t for d, t in calls)
    doc = table.to_dict()
    assert doc['gears']['nose']['paper']['implied']['kcr'] == pytest.approx(0.1 / 0.6)
    assert doc['gears']['nose']['simulation']['zn']['pid'] == g.simulation.zn.pid.to_dict()
    with pytest.raises(KeyError):
        table['left_main']
    assert isinstance(g.simulation.zn.p, PidGains)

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

"""Tests of gear_control.pid.DiscretePid against the documented discrete law."""

import math
import subprocess
import sys

from gear_control.errors import ControlError, MeasurementError, ShapeMismatchError
from gear_control.law import StrutSample
from gear_control.params import ControllerParams, MAIN_GAINS, NOSE_GAINS, PidGains, PidParams
from gear_control.pid import DiscretePid, PidLaw
from gear_hil.base.errors import ParameterError
import numpy as np
import pytest

DT = 0.001
BIG = 1.0e3  # an output limit that is never reached


def gains_only(kp=0.0, ki=0.0, kd=0.0, tf=0.0025, limit=BIG, aw='conditional_integration'):
    """Return PidParams with the given gains and limit."""
    return PidParams(gains=PidGains(kp, ki, kd), derivative_filter_time_constant_s=tf,
                     output_limit_m=limit, anti_windup=aw)


def reference(p, measurements, dt=DT):
    """Apply the documented law in plain Python; return l, u, I (after) and saturated."""
    g = p.gains
    tf = p.derivative_filter_time_constant_s
    a = math.exp(-dt / tf) if tf > 0.0 else 0.0
    c = g.kd_s * (1.0 - a) / dt
    lim = p.output_limit_m
    aw = p.anti_windup == 'conditional_integration'
    integ, deriv, e_prev = 0.0, 0.0, None
    out = []
    for s in measurements:
        e = p.reference_m - float(s)
        if e_prev is None:
            e_prev = e
        deriv = a * deriv + c * (e - e_prev)
        u = g.kp * e + integ + deriv
        l_k = min(max(u, -lim), lim)
        inc = g.ki_per_s * dt * e
        if aw:
            if (u > lim and e > 0.0) or (u < -lim and e < 0.0):
                inc = 0.0
            integ = min(max(integ + inc, -lim), lim)
        else:
            integ += inc
        e_prev = e
        out.append((l_k, u, integ, abs(u) > lim))
    l_, u_, i_, s_ = (np.array(col) for col in zip(*out))
    return l_, u_, i_, s_


def run(pid, measurements):
    """Step ``pid`` over the leading axis of ``measurements``; return outputs, I, flags."""
    out, integ, sat = [], [], []
    for s in measurements:
        out.append(pid.update(s))
        integ.append(pid.integrator_m)
        sat.append(pid.saturated)
    return np.array(out), np.array(integ), np.array(sat)


# ---------------------------------------------------------------- step responses (e)

def test_proportional_only_output_is_exactly_kp_e():
    rng = np.random.default_rng(1)
    s = rng.normal(0.0, 0.01, 200)
    out, integ, _ = run(DiscretePid(gains_only(kp=0.37), DT), s)
    assert np.array_equal(out, 0.37 * (0.0 - s))
    assert not integ.any()


def test_integral_only_ramps_at_ki_e_per_second():
    ki, e = 190.0, 2.0e-3
    out, _, _ = run(DiscretePid(gains_only(ki=ki), DT), np.full(500, -e))
    k = np.arange(500)
    # Forward Euler: l_k = ki h e k (l_0 = 0: e_k enters the integral from step k + 1).
    np.testing.assert_allclose(out, ki * DT * e * k, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(np.diff(out) / DT, ki * e, rtol=1e-9)


@pytest.mark.parametrize('tf', [0.0025, 0.01, 0.0])
def test_derivative_of_ramp_settles_to_kd_slope_with_the_filter_time_constant(tf):
    kd, v = 0.0025, 0.03  # error ramp of 30 mm/s
    k = np.arange(200)
    out, _, _ = run(DiscretePid(gains_only(kd=kd, tf=tf), DT), -(v * DT * k))
    # Closed form of the ramp-invariant discretisation: l_k = kd v (1 - exp(-t_k/Tf)).
    expected = kd * v * (1.0 - np.exp(-k * DT / tf)) if tf else kd * v * (k > 0)
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-18)
    assert out[0] == 0.0  # first sample initialises the filter: no kick


def test_first_update_gives_no_derivative_kick():
    pid = DiscretePid(gains_only(kp=0.1, kd=0.0025), DT)
    assert pid.update(-0.05) == pytest.approx(0.1 * 0.05, rel=1e-15)
    assert pid.update(-0.05) == pytest.approx(0.1 * 0.05, rel=1e-15)


@pytest.mark.parametrize('gains', [NOSE_GAINS, MAIN_GAINS], ids=['nose', 'main'])
def test_paper_gains_step_response_matches_the_analytic_discrete_response(gains):
    tf, step, n = 0.0025, 1.0e-3, 300
    p = PidParams(gains=gains, derivative_filter_time_constant_s=tf, output_limit_m=BIG)
    s = np.r_[0.0, np.full(n - 1, -step)]  # e = 0 at k = 0, then a 1 mm step at t_1
    out, _, _ = run(DiscretePid(p, DT), s)
    k = np.arange(1, n)
    a = math.exp(-DT / tf)
    c = gains.kd_s * (1.0 - a) / DT
    expected = gains.kp * step + gains.ki_per_s * DT * step * (k - 1) + c * step * a ** (k - 1)
    assert out[0] == 0.0
    np.testing.assert_allclose(out[1:], expected, rtol=1e-12)
    # Against the continuous PID kp E + ki E t + (kd/Tf) E exp(-t/Tf), t = t_k - t_1:
    # the integral agrees at the samples, the derivative pulse keeps its area kd E.
    t = (k - 1) * DT
    pi_part = gains.kp * step + gains.ki_per_s * step * t
    np.testing.assert_allclose(out[1:][t > 20 * tf], pi_part[t > 20 * tf], rtol=1e-6)
    assert np.sum(out[1:] - pi_part) * DT == pytest.approx(gains.kd_s * step, rel=1e-6)


# ---------------------------------------------------------------- state space

@pytest.mark.parametrize('gains', [NOSE_GAINS, MAIN_GAINS, PidGains(0.3, 20.0, 0.01)])
@pytest.mark.parametrize('e0', [0.0, 2.0e-3])
def test_linear_state_space_equals_update_when_unsaturated(gains, e0):
    p = PidParams(gains=gains, output_limit_m=BIG)
    pid = DiscretePid(p, DT)
    a_m, b_m, c_m, d_m = pid.linear_state_space()
    rng = np.random.default_rng(2)
    e = np.r_[e0, rng.normal(0.0, 1e-3, 400)]
    out, _, sat = run(pid, -e)
    assert not sat.any()
    cf = gains.kd_s * (1.0 - math.exp(-DT / 0.0025)) / DT
    x = np.array([[0.0], [-cf * e0]])  # state after the first-sample initialisation
    ss = []
    for ek in e:
        ss.append((c_m @ x + d_m * ek).item())
        x = a_m @ x + b_m * ek
    np.testing.assert_allclose(out, ss, rtol=1e-12, atol=1e-18)
    assert sorted(np.linalg.eigvals(a_m)) == pytest.approx([math.exp(-DT / 0.0025), 1.0])


def test_linear_state_space_of_a_bank_needs_a_gear():
    bank = DiscretePid.bank(ControllerParams(), DT)
    scalar = DiscretePid(ControllerParams().nose, DT)
    for m_bank, m_scalar in zip(bank.linear_state_space(0), scalar.linear_state_space()):
        assert np.array_equal(m_bank, m_scalar)
    with pytest.raises(ValueError):
        bank.linear_state_space()


# ---------------------------------------------------------------- reference law

@pytest.mark.parametrize('aw', ['conditional_integration', 'none'])
@pytest.mark.parametrize('gains', [NOSE_GAINS, MAIN_GAINS], ids=['nose', 'main'])
def test_matches_the_reference_law_through_saturation(gains, aw):
    p = PidParams(gains=gains, anti_windup=aw)
    rng = np.random.default_rng(3)
    s = np.cumsum(rng.normal(0.0, 3e-4, 1500)) + 4e-3 * np.sin(np.arange(1500) * 0.01)
    out, integ, sat = run(DiscretePid(p, DT), s)
    l_ref, _, i_ref, s_ref = reference(p, s)
    assert sat.any() and not sat.all()
    np.testing.assert_allclose(out, l_ref, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(integ, i_ref, rtol=1e-12, atol=1e-15)
    assert np.array_equal(sat, s_ref)


# ---------------------------------------------------------------- anti-windup

def exit_index(output, limit):
    """Return the first index at which the output is below the upper limit."""
    below = np.flatnonzero(output < limit)
    return int(below[0]) if below.size else len(output)


@pytest.mark.parametrize('gains', [NOSE_GAINS, MAIN_GAINS], ids=['nose', 'main'])
def test_anti_windup_leaves_saturation_within_the_derived_bound(gains):
    lim = 0.001
    kp, kih = gains.kp, gains.ki_per_s * DT
    err = 0.5 * lim / kp          # kp E = L/2: it is the integral that saturates
    hold, after = 2000, 3000      # 2 s saturated, then the error reverses
    s = np.r_[np.full(hold, -err), np.full(after, err)]
    p = PidParams(gains=gains, output_limit_m=lim)
    out, integ, sat = run(DiscretePid(p, DT), s)
    # Bound. While e = +E the derivative is 0 and I grows only while kp E + I <= L, so
    # I_N <= L - kp E + ki h E. At reversal D <= 0, u = -kp E + I_N - j ki h E + D, hence
    # the output is off the upper limit after at most j* samples:
    i_bound = lim - kp * err + kih * err
    j_star = math.ceil(max(0.0, i_bound - kp * err - lim) / (kih * err))
    assert integ[:hold].max() <= i_bound * (1 + 1e-12)
    assert np.abs(integ).max() <= lim
    assert sat[hold // 2:hold].all()
    j_aw = exit_index(out[hold:], lim)
    assert j_aw <= j_star <= 1
    # No anti-windup: I_N = N ki h E, and the output stays at +L until the integral has
    # unwound, about N - (L + kp E)/(ki h E) samples.
    l_ref, _, i_ref, _ = reference(p.replace(anti_windup='none'), s)
    out_none, _, _ = run(DiscretePid(p.replace(anti_windup='none'), DT), s)
    np.testing.assert_allclose(out_none, l_ref, rtol=0.0, atol=1e-15)
    j_none = exit_index(l_ref[hold:], lim)
    predicted = hold - (lim + kp * err) / (kih * err)
    assert abs(j_none - predicted) <= 2.0 + 2.0 * gains.kd_s / (kih * DT)
    assert j_none > 100 * max(j_aw, 1)
    assert i_ref[hold - 1] == pytest.approx(hold * kih * err, rel=1e-9)


def test_integrator_is_bounded_by_the_limit_under_large_random_errors():
    p = PidParams(gains=MAIN_GAINS)
    rng = np.random.default_rng(4)
    pid = DiscretePid.bank([p, p.replace(output_limit_m=0.003)], DT, batch=8)
    lims = np.array([0.001, 0.003])
    for _ in range(2000):
        pid.update(rng.normal(0.02, 0.05, (8, 2)))
        assert np.all(np.abs(pid.integrator_m) <= lims)


# ---------------------------------------------------------------- limits, property style

def test_output_is_within_limits_and_saturated_flags_are_right_for_random_inputs():
    rng = np.random.default_rng(5)
    for trial in range(25):
        params = [PidParams(
            gains=PidGains(rng.uniform(0.0, 2.0), rng.uniform(0.0, 500.0),
                           rng.uniform(0.0, 0.01)),
            reference_m=rng.normal(0.0, 1e-3),
            derivative_filter_time_constant_s=rng.choice([0.0, rng.uniform(5e-4, 0.02)]),
            output_limit_m=10.0 ** rng.uniform(-4.0, -2.0),
            anti_windup=str(rng.choice(['conditional_integration', 'none'])))
            for _ in range(3)]
        scale = 10.0 ** rng.uniform(-4.0, -1.0)
        s = rng.normal(0.0, scale, (300, 2, 3))
        s[rng.random((300, 2, 3)) < 0.02] *= 50.0  # occasional large jumps
        pid = DiscretePid.bank(params, DT, batch=2)
        lim = np.array([q.output_limit_m for q in params])
        for k in range(300):
            out = pid.update(s[k])
            u = pid.unsaturated_output_m
            sat = pid.saturated
            assert np.all(np.abs(out) <= lim)
            assert np.array_equal(sat, np.abs(u) > lim)
            lim_full = np.broadcast_to(lim, sat.shape)
            assert np.array_equal(out[sat], np.sign(u[sat]) * lim_full[sat])
            assert np.array_equal(out[~sat], u[~sat])
        if trial < 5:  # and against the plain reference law, element by element
            pid.reset()
            hist = np.array([pid.update(sk) for sk in s])
            for j in range(3):
                for b in range(2):
                    l_ref = reference(params[j], s[:, b, j])[0]
                    np.testing.assert_allclose(hist[:, b, j], l_ref, rtol=0.0, atol=1e-15)


# ---------------------------------------------------------------- bank vs scalar

def test_bank_with_batch_equals_fifteen_scalar_controllers_bit_for_bit():
    nose = PidParams(gains=NOSE_GAINS, output_limit_m=0.0008)
    left = PidParams(gains=MAIN_GAINS, derivative_filter_time_constant_s=0.004)
    right = PidParams(gains=MAIN_GAINS, reference_m=2e-4, anti_windup='none')
    rng = np.random.default_rng(6)
    s = np.cumsum(rng.normal(0.0, 4e-4, (600, 5, 3)), axis=0)
    bank = DiscretePid.bank([nose, left, right], DT, batch=5)
    assert bank.shape == (5, 3)
    out, integ, sat = run(bank, s)
    assert sat.any() and not sat.all()
    for b in range(5):
        for j, p in enumerate((nose, left, right)):
            o1, i1, s1 = run(DiscretePid(p, DT), s[:, b, j])
            assert np.array_equal(out[:, b, j], o1)
            assert np.array_equal(integ[:, b, j], i1)
            assert np.array_equal(sat[:, b, j], s1)


def test_bank_from_controller_params_without_batch():
    rng = np.random.default_rng(7)
    s = rng.normal(0.0, 1e-3, (200, 3))
    out, _, _ = run(DiscretePid.bank(ControllerParams(), DT), s)
    assert out.shape == (200, 3)
    for j, p in enumerate(ControllerParams().per_gear()):
        assert np.array_equal(out[:, j], run(DiscretePid(p, DT), s[:, j])[0])


# ---------------------------------------------------------------- reset, errors, misc

def test_reset_restores_the_initial_behaviour():
    pid = DiscretePid(PidParams(gains=NOSE_GAINS), DT)
    s = np.random.default_rng(8).normal(0.0, 5e-3, 300)
    first = run(pid, s)[0]
    pid.reset()
    assert (pid.integrator_m, pid.output_m, pid.saturated) == (0.0, 0.0, False)
    assert np.array_equal(run(pid, s)[0], first)


def test_reset_integrator_clears_only_the_integral_term():
    pid = DiscretePid(gains_only(kp=0.1, ki=10.0, kd=0.0025), DT)
    for _ in range(50):
        pid.update(-1e-3)
    assert pid.integrator_m == pytest.approx(50 * 10.0 * DT * 1e-3)
    pid.reset_integrator()
    assert pid.integrator_m == 0.0
    assert pid.update(-1e-3) == pytest.approx(0.1 * 1e-3, rel=1e-12)  # P only: D is 0


def test_reset_integrator_with_a_per_gear_mask():
    bank = DiscretePid.bank([gains_only(ki=10.0)] * 3, DT, batch=4)
    for _ in range(10):
        bank.update(np.full((4, 3), -1e-3))
    bank.reset_integrator(np.array([False, True, False]))
    integ = bank.integrator_m
    assert not integ[:, 1].any() and integ[:, [0, 2]].all()
    with pytest.raises(ShapeMismatchError):
        bank.reset_integrator(np.ones(4, dtype=bool))


def test_wrong_shape_raises_value_error():
    bank = DiscretePid.bank(ControllerParams(), DT, batch=5)
    for bad in (np.zeros(3), np.zeros((3, 5)), 0.0):
        with pytest.raises(ValueError):
            bank.update(bad)
    with pytest.raises(ShapeMismatchError):
        DiscretePid(PidParams(), DT).update(np.zeros(1))


def test_non_finite_measurement_raises_and_leaves_the_state_unchanged():
    pid = DiscretePid.bank(ControllerParams(), DT)
    pid.update(np.array([1e-3, -2e-3, 0.5e-3]))
    before = (pid.integrator_m, pid.output_m)
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(MeasurementError):
            pid.update(np.array([0.0, bad, 0.0]))
    assert issubclass(MeasurementError, (ControlError, ValueError))
    assert np.array_equal(pid.integrator_m, before[0])
    assert np.array_equal(pid.output_m, before[1])
    unchecked = DiscretePid(PidParams(), DT, check_finite=False)
    assert math.isnan(unchecked.update(math.nan))


@pytest.mark.parametrize('dt', [0.0, -1e-3, math.nan, math.inf])
def test_invalid_sample_period_names_dt_s(dt):
    with pytest.raises(ParameterError) as info:
        DiscretePid(PidParams(), dt)
    assert info.value.field == 'dt_s'


def test_returned_arrays_are_copies():
    bank = DiscretePid.bank(ControllerParams(), DT)
    out = bank.update(np.full(3, -2e-4))
    kept = out.copy()
    bank.update(np.full(3, 5e-4))
    assert np.array_equal(out, kept)  # not overwritten by the next step
    integ = bank.integrator_m
    bank.integrator_m[:] = 99.0
    bank.output_m[:] = 99.0
    assert np.array_equal(bank.integrator_m, integ)
    assert np.all(np.abs(bank.output_m) <= 0.001)


def test_scalar_controller_returns_python_scalars():
    pid = DiscretePid(PidParams(), DT)
    assert type(pid.update(1e-3)) is float
    assert type(pid.integrator_m) is float
    assert type(pid.saturated) is bool
    assert pid.shape == () and pid.dt_s == DT


def test_importing_the_core_does_not_import_ros():
    code = ('import sys, gear_control; '
            'bad = [m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "std_msgs", "sensor_msgs", "builtin_interfaces")]; '
            'assert not bad, bad')
    subprocess.run([sys.executable, '-c', code], check=True)


def test_scalar_controller_takes_numpy_scalars_and_keeps_state_on_bad_input():
    p = PidParams(gains=MAIN_GAINS)
    a, b = DiscretePid(p, DT), DiscretePid(p, DT)
    rng = np.random.default_rng(9)
    for s in rng.normal(0.0, 2e-3, 50):
        out = a.update(np.float64(s))
        assert type(out) is float and out == b.update(float(s)) == b.output_m
        assert a.update(np.array(s)) == b.update(s)
    before = (a.integrator_m, a.output_m, a.unsaturated_output_m, a.saturated)
    with pytest.raises(MeasurementError, match='nan'):
        a.update(math.nan)
    with pytest.raises(ShapeMismatchError):
        a.update([1e-3])
    assert (a.integrator_m, a.output_m, a.unsaturated_output_m, a.saturated) == before
    assert a.update(1e-3) == b.update(1e-3)


def test_scalar_reset_integrator_with_a_mask():
    pid = DiscretePid(gains_only(ki=10.0), DT)
    for _ in range(10):
        pid.update(-1e-3)
    pid.reset_integrator(np.False_)
    assert pid.integrator_m > 0.0
    pid.reset_integrator(np.True_)
    assert pid.integrator_m == 0.0
    with pytest.raises(ShapeMismatchError):
        pid.reset_integrator(np.ones(3, dtype=bool))


def test_pid_law_is_discrete_pid_bit_for_bit():
    rng = np.random.default_rng(7)
    strokes = rng.normal(0.0, 0.004, 400)
    for gear in ('nose', 'left_main'):
        p = PidLaw.default_params(gear)
        assert p == getattr(ControllerParams(), gear)
        law, pid = PidLaw(p, DT), DiscretePid(p, DT)
        for k, s in enumerate(strokes):
            got = law.update(StrutSample(k, float(s), 1.0, 2.0, 3.0))
            assert got == pid.update(float(s))
        assert law.terms()['integral_m'] == pid.integrator_m
        assert law.terms()['saturated'] == pid.saturated
    bank = PidLaw.bank(ControllerParams().per_gear(), DT, batch=2)
    ref = DiscretePid.bank(ControllerParams(), DT, batch=2)
    for k in range(50):
        s = rng.normal(0.0, 0.004, (2, 3))
        np.testing.assert_array_equal(bank.update(StrutSample(k, s, s, s)), ref.update(s))
    bank.reset()
    ref.reset()
    np.testing.assert_array_equal(bank.update(StrutSample(0, s, s, s)), ref.update(s))


def test_pid_law_linearisation_is_the_pids_on_the_stroke():
    p = PidLaw.default_params('nose')
    lin = PidLaw(p, DT).linear_state_space()
    a, b, c, d = DiscretePid(p, DT).linear_state_space()
    assert lin.inputs == ('stroke_m',) and lin.output == 'spool_m'
    np.testing.assert_array_equal(lin.b, -b)
    np.testing.assert_array_equal(lin.d, -d)
    np.testing.assert_array_equal(lin.a, a)


def test_pid_law_terms_are_reference_error_and_the_p_i_d_terms_of_each_update():
    from gear_control.pid import PID_TERMS

    p = PidParams(gains=PidGains(kp=0.6, ki_per_s=190.0, kd_s=0.0025), reference_m=1e-4)
    law = PidLaw(p, DT)
    assert tuple(law.terms()) == PID_TERMS  # before the first update too (the names)
    assert all(law.terms()[n] == 0.0 for n in PID_TERMS if n != 'reference_m')
    rng = np.random.default_rng(3)
    a = math.exp(-DT / p.derivative_filter_time_constant_s)
    c = p.gains.kd_s * (1.0 - a) / DT
    i_next, d_prev, e_prev, clipped = 0.0, 0.0, None, 0
    for k, s in enumerate(rng.normal(0.0, 0.003, 300)):
        out = law.update(StrutSample(k, float(s), 0.0, 0.0))
        t = law.terms()
        assert tuple(t) == PID_TERMS
        e = 1e-4 - float(s)
        assert t['reference_m'] == 1e-4 and t['error_m'] == e
        assert t['p_term_m'] == 0.6 * e
        assert t['i_term_m'] == i_next  # the integral the update used, I_k
        d = 0.0 if e_prev is None else a * d_prev + c * (e - e_prev)  # D_k, no first kick
        assert t['d_term_m'] == pytest.approx(d, rel=1e-9, abs=1e-18)
        assert t['p_term_m'] + t['i_term_m'] + t['d_term_m'] == pytest.approx(
            t['unsaturated_m'], rel=1e-12, abs=1e-18)
        assert t['output_m'] == out and t['saturated'] == (out != t['unsaturated_m'])
        i_next, d_prev, e_prev = t['integral_m'], t['d_term_m'], e
        clipped += t['saturated']
    assert 0 < clipped < 300  # both sides of the limit were exercised
    law.reset()
    assert law.terms()['error_m'] == 0.0 and law.terms()['i_term_m'] == 0.0


def test_a_pid_banks_terms_are_its_scalar_pids_bit_for_bit():
    rng = np.random.default_rng(11)
    params = ControllerParams().per_gear()
    bank = PidLaw.bank(params, DT, batch=2)
    scalars = [[PidLaw(p, DT) for p in params] for _ in range(2)]
    for k in range(80):
        s = rng.normal(0.0, 0.004, (2, 3))
        bank.update(StrutSample(k, s, s, s))
        for b in range(2):
            for g in range(3):
                scalars[b][g].update(StrutSample(k, float(s[b, g]), 0.0, 0.0))
        terms = bank.terms()
        for name, value in terms.items():
            want = [[scalars[b][g].terms()[name] for g in range(3)] for b in range(2)]
            np.testing.assert_array_equal(np.asarray(value, dtype=float),
                                          np.asarray(want, dtype=float), err_msg=name)
    bank.reset()
    assert np.all(bank.terms()['i_term_m'] == 0.0) and np.all(bank.terms()['error_m'] == 0.0)

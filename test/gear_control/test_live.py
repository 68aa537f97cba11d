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

"""Tests of gear_control.live: each built-in law's live parameters, validated and bumpless."""

import math

from gear_control.errors import LawError
from gear_control.law import StrutSample
from gear_control.laws import load_law
from gear_control.live import live_fields, LiveLaw, spec_live_fields
from gear_control.params import ControllerParams
from gear_control.pid import DiscretePid, PidLaw
from gear_control.skyhook import CompensatedSkyhook, Skyhook
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.sim.lqr import Lqr, LqrParams
import numpy as np
import pytest

DT = 0.001
MAIN = ControllerParams().left_main


def strokes(n, seed=0):
    """Return strut deflections (m) that saturate the valve now and then."""
    rng = np.random.default_rng(seed)
    return [float(v) for v in 0.003 * np.sin(0.3 * np.arange(n)) + rng.normal(0, 5e-4, n)]


class ReferencePid:
    """The documented PID with its terms kept apart: I and the filtered derivative D.

    A gain change keeps both terms (the bumpless rule of DiscretePid.retune); with
    conditional integration I is clamped to the new limit.
    """

    def __init__(self, p, dt=DT):
        self.p, self.dt = p, dt
        self.i = self.d = self.e_prev = 0.0
        self.first = True

    def update(self, s):
        p, g = self.p, self.p.gains
        a = math.exp(-self.dt / p.derivative_filter_time_constant_s)
        c = g.kd_s * (1 - a) / self.dt
        e = p.reference_m - s
        if self.first:
            self.e_prev, self.d, self.first = e, 0.0, False
        d = a * self.d + c * (e - self.e_prev)
        u = g.kp * e + self.i + d
        lim = p.output_limit_m
        out = min(lim, max(-lim, u))
        if (u - out) * e <= 0:
            self.i += g.ki_per_s * self.dt * e
        self.i = min(lim, max(-lim, self.i))
        self.d, self.e_prev = d, e
        return out

    def retune(self, p):
        self.p = p
        self.i = min(p.output_limit_m, max(-p.output_limit_m, self.i))


def test_the_built_in_laws_name_their_live_parameters():
    assert live_fields(PidLaw) == ('gains.kp', 'gains.ki_per_s', 'gains.kd_s',
                                   'output_limit_m')
    assert 'skyhook_damping_n_s_per_m' in live_fields(CompensatedSkyhook)
    assert 'valve.force_sign' not in live_fields(Skyhook)
    assert live_fields(Lqr) == ('gain_margin',)
    assert spec_live_fields(load_law('lqr')) == ('gain_margin',)
    assert spec_live_fields(load_law('pid'))[:2] == ('nose.gains.kp', 'nose.gains.ki_per_s')
    assert len(spec_live_fields(load_law('skyhook'))) == 3 * len(live_fields(Skyhook))

    class NoRetune:
        LIVE = ('gain',)
    assert live_fields(NoRetune) == ()


def test_a_new_ki_leaves_the_integral_term_and_the_next_command_alone():
    s = strokes(200)
    tuned, same = DiscretePid(MAIN, DT), DiscretePid(MAIN, DT)
    for s_k in s[:100]:
        tuned.update(s_k)
        same.update(s_k)
    integral = tuned.integrator_m
    tuned.retune(MAIN.replace(gains=MAIN.gains.replace(ki_per_s=20.0)))()
    assert tuned.integrator_m == integral
    # I_(k+1) was integrated with the old ki: the next command is the old law's, exactly.
    assert tuned.update(s[100]) == same.update(s[100])
    after = [tuned.update(s_k) for s_k in s[101:]]
    assert after != [same.update(s_k) for s_k in s[101:]]


@pytest.mark.parametrize('change', [
    {'gains': {'kp': 0.2}}, {'gains': {'ki_per_s': 50.0}}, {'gains': {'kd_s': 0.002}},
    {'output_limit_m': 0.0004}, {'gains': {'kp': 1.5, 'kd_s': 0.0}, 'output_limit_m': 0.002}])
def test_a_retuned_pid_runs_on_from_its_terms_as_the_documented_law(change):
    s = strokes(300, seed=1)
    new = from_mapping(type(MAIN), change, base=MAIN)
    pid, ref = DiscretePid(MAIN, DT), ReferencePid(MAIN)
    bank = DiscretePid.bank([MAIN, MAIN, MAIN], DT)
    got, want, banked = [], [], []
    for k, s_k in enumerate(s):
        if k == 150:
            pid.retune(new)()
            ref.retune(new)
            bank.retune([new, MAIN, new])()
        got.append(pid.update(s_k))
        want.append(ref.update(s_k))
        banked.append(bank.update(np.array([s_k, s_k, s_k])))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    # A bank retunes per gear, bit for bit a single controller's.
    banked = np.array(banked)
    assert list(banked[:, 0]) == got and list(banked[:, 2]) == got
    untouched = DiscretePid(MAIN, DT)
    assert list(banked[:, 1]) == [untouched.update(x) for x in s]


def test_a_smaller_limit_clamps_the_integral_term_too():
    pid = DiscretePid(MAIN, DT)
    for _ in range(50):
        pid.update(-0.0005)  # the integral term grows until the output saturates
    assert pid.integrator_m > 0.0005
    pid.retune(MAIN.replace(output_limit_m=0.0002))()
    assert pid.integrator_m == 0.0002
    assert pid.update(-0.0005) == 0.0002


@pytest.mark.parametrize('field, value', [
    ('reference_m', 0.01), ('derivative_filter_time_constant_s', 0.01),
    ('anti_windup', 'none')])
def test_the_pid_refuses_to_change_its_structure_live_and_keeps_running(field, value):
    pid = PidLaw(MAIN, DT)
    pid.update(StrutSample(0, 0.001, 0.0, 0.0))
    with pytest.raises(LawError, match=field):
        pid.retune(MAIN.replace(**{field: value}))
    assert pid.pid.params == (MAIN,)


def _sky_samples(n):
    rng = np.random.default_rng(2)
    return [StrutSample(k, *map(float, rng.normal(0, 1, 4) * (0.004, 0.05, 1e4, 2.0)))
            for k in range(n)]


@pytest.mark.parametrize('cls', [CompensatedSkyhook, Skyhook])
def test_a_retuned_skyhook_keeps_its_velocity_estimate(cls):
    p = cls.default_params('left_main')
    new = p.replace(skyhook_damping_n_s_per_m=80000.0, velocity_leak_time_constant_s=0.5,
                    damping_fraction=0.5)
    law = cls(p, DT)
    samples = _sky_samples(40)
    for x in samples[:20]:
        law.update(x)
    v = law.terms()['velocity_estimate_m_per_s']
    law.retune(new)()
    fresh = cls(new, DT)
    fresh.update(StrutSample(0, 0.0, 0.0, 0.0, v / (0.5 * (1 - math.exp(-DT / 0.5)))))
    # From the same velocity estimate, the retuned law is the new law: no bump.
    lam = math.exp(-DT / 0.5)
    x = samples[20]
    out = law.update(x)
    assert law.terms()['velocity_estimate_m_per_s'] == pytest.approx(
        lam * v + 0.5 * (1 - lam) * x.attachment_accel_m_per_s2, rel=1e-12)
    force = (-0.5 * p.strut_damping_n_s_per_m * x.stroke_rate_m_per_s
             + 80000.0 * law.terms()['velocity_estimate_m_per_s'])
    assert law.terms()['force_demand_n'] == pytest.approx(force, rel=1e-12)
    assert out == pytest.approx(p.valve.clip(p.valve.spool_for(force)), rel=1e-12)


def test_a_skyhook_bank_retunes_per_gear_as_its_single_laws():
    gears = [Skyhook.default_params(g) for g in ('nose', 'left_main', 'right_main')]
    new = [g.replace(skyhook_damping_n_s_per_m=10000.0 * (i + 1)) for i, g in enumerate(gears)]
    bank, singles = Skyhook.bank(gears, DT), [Skyhook(g, DT) for g in gears]
    for k, x in enumerate(_sky_samples(30)):
        if k == 15:
            bank.retune(new)()
            for law, p in zip(singles, new):
                law.retune(p)()
        arr = StrutSample(k, *(np.full(3, getattr(x, f)) for f in (
            'stroke_m', 'stroke_rate_m_per_s', 'active_force_n', 'attachment_accel_m_per_s2')))
        np.testing.assert_allclose(bank.update(arr), [law.update(x) for law in singles],
                                   rtol=1e-12, atol=0)


def test_the_skyhook_refuses_a_skyhook_damping_without_the_imu_and_a_new_porting():
    p = CompensatedSkyhook.default_params('nose').replace(skyhook_damping_n_s_per_m=0.0)
    law = CompensatedSkyhook(p, DT)
    assert not law.needs_imu
    with pytest.raises(LawError, match='without the IMU'):
        law.retune(p.replace(skyhook_damping_n_s_per_m=1000.0))
    with pytest.raises(LawError, match='force_sign'):
        law.retune(p.replace(valve=p.valve.replace(force_sign=1.0)))
    law.retune(p.replace(damping_fraction=0.3))()
    assert law.params == (p.replace(damping_fraction=0.3),)


def test_a_new_lqr_gain_margin_scales_the_next_demand_and_keeps_the_estimate():
    p = LqrParams()
    tuned, same = Lqr(p, 0.002), Lqr(p, 0.002)
    rng = np.random.default_rng(3)
    samples = [StrutSample(k, *(rng.normal(0, 1, 3) * s for s in (0.003, 0.03, 3000.0)))
               for k in range(30)]
    for x in samples[:20]:
        tuned.update(x)
        same.update(x)
    tuned.retune(p.replace(gain_margin=2.4))()
    tuned.update(samples[20])
    same.update(samples[20])
    a, b = tuned.terms(), same.terms()
    np.testing.assert_array_equal(a['stroke_estimate_m'], b['stroke_estimate_m'])
    np.testing.assert_allclose(a['force_demand_n'], b['force_demand_n'] / 2.0, rtol=1e-12)
    with pytest.raises(LawError, match='new design'):
        tuned.retune(p.replace(gain_margin=2.4, travel_scale_m=0.2))


def test_a_change_is_validated_as_a_params_file_and_is_all_or_nothing():
    law = PidLaw(MAIN, DT)
    live = LiveLaw(law, MAIN, live_fields(PidLaw), 'pid.')
    with pytest.raises(ParameterError) as yaml_error:
        from_mapping(type(MAIN), {'output_limit_m': 0.0})
    with pytest.raises(ParameterError) as live_error:
        live.prepare({'pid.gains.kp': 0.3, 'pid.output_limit_m': 0.0})
    assert live_error.value.field == 'pid.output_limit_m'
    assert live_error.value.reason == yaml_error.value.reason  # the same validation
    assert live.params == MAIN and law.pid.params == (MAIN,)  # kp did not change either
    for name in ('pid.reference_m', 'dt_s', 'gains.kp'):
        with pytest.raises(ParameterError, match='cannot change while the node runs'):
            live.prepare({name: 0.1})
    change = live.prepare({'pid.gains.kp': 0.3, 'pid.output_limit_m': 0.002})
    assert law.pid.params == (MAIN,)  # prepared, not applied
    assert change.summary() == 'pid.gains.kp: 0.6 -> 0.3, pid.output_limit_m: 0.001 -> 0.002'
    limits = []
    live = LiveLaw(law, MAIN, live_fields(PidLaw), 'pid.',
                   on_commit=lambda p: limits.append(p.output_limit_m))
    live.apply(live.prepare({'pid.gains.kp': 0.3, 'pid.output_limit_m': 0.002}))
    assert law.pid.params[0].gains.kp == 0.3 and live.params.output_limit_m == 0.002
    assert limits == [0.002]


def test_a_central_bank_takes_each_gears_section_and_a_law_refusal_is_one_line():
    spec = load_law('skyhook')
    params = spec.params()
    bank = spec.bank(params, DT, None)
    live = LiveLaw(bank, params, spec_live_fields(spec), 'law.', spec.per_gear)
    live.apply(live.prepare({'law.right_main.skyhook_damping_n_s_per_m': 1234.0}))
    assert bank.params[2].skyhook_damping_n_s_per_m == 1234.0
    assert bank.params[0] == params.nose
    no_imu = spec.params({'all_gears': {'skyhook_damping_n_s_per_m': 0.0}})
    live = LiveLaw(spec.bank(no_imu, DT, None), no_imu, spec_live_fields(spec), 'law.',
                   spec.per_gear)
    with pytest.raises(ParameterError) as info:
        live.prepare({'law.nose.skyhook_damping_n_s_per_m': 10.0})
    assert info.value.field == 'law.nose.skyhook_damping_n_s_per_m'
    assert 'without the IMU' in str(info.value) and '\n' not in str(info.value)


class BuggyRetune(PidLaw):
    """A user's law whose retune has a bug (not a LawError: a TypeError, a KeyError...)."""

    def __init__(self, params, dt_s, error):
        super().__init__(params, dt_s)
        self.error = error

    def retune(self, params):
        """Fail as a bug would."""
        raise self.error


@pytest.mark.parametrize('error, reason', [
    (TypeError("unsupported operand type(s) for *: 'NoneType' and 'float'"),
     "retune raised TypeError: unsupported operand type(s) for *: 'NoneType' and 'float'"),
    (KeyError('gains'), "retune raised KeyError: 'gains'"),
    (AttributeError('no kp'), 'retune raised AttributeError: no kp'),
])
def test_any_exception_of_a_laws_retune_is_a_one_line_refusal_and_changes_nothing(
        error, reason):
    law = BuggyRetune(MAIN, DT, error)
    live = LiveLaw(law, MAIN, live_fields(PidLaw), 'pid.')
    with pytest.raises(ParameterError) as info:
        live.prepare({'pid.gains.kp': 0.3})
    assert info.value.field == 'pid.gains.kp' and info.value.reason == reason
    assert live.params == MAIN and law.pid.params == (MAIN,)


def test_a_commit_that_raises_leaves_the_old_parameters_named_and_on_commit_uncalled():
    law = PidLaw(MAIN, DT)
    calls = []
    live = LiveLaw(law, MAIN, live_fields(PidLaw), 'pid.', on_commit=calls.append)
    change = live.prepare({'pid.gains.kp': 0.3})

    def broken() -> None:
        raise RuntimeError('half done')
    with pytest.raises(RuntimeError, match='half done'):
        live.apply(type(change)(change.params, change.values, change.previous, broken))
    assert live.params == MAIN and calls == []


def test_a_new_kp_steps_the_next_command_by_delta_kp_times_the_error_and_kd_by_its_change():
    small = [1e-5 * math.sin(0.3 * k) for k in range(21)]  # never at the limit
    a = math.exp(-DT / MAIN.derivative_filter_time_constant_s)
    for gains in (MAIN.gains.replace(kp=0.9), MAIN.gains.replace(kd_s=1e-4)):
        tuned, untuned = DiscretePid(MAIN, DT), DiscretePid(MAIN, DT)
        for s in small[:20]:
            tuned.update(s)
            untuned.update(s)
        e_prev = tuned.error_m
        tuned.retune(MAIN.replace(gains=gains))()
        step = tuned.update(small[20]) - untuned.update(small[20])
        e = tuned.error_m
        d_kp, d_c = gains.kp - MAIN.gains.kp, (gains.kd_s - MAIN.gains.kd_s) * (1 - a) / DT
        # kp: on the present error at once; kd (c = kd (1 - a) / h): on its change only.
        assert step == pytest.approx(d_kp * e + d_c * (e - e_prev), rel=1e-9, abs=1e-18)
        assert step != 0.0

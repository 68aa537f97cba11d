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

"""Tests of gear_hil.sim.simulate: the documented step order, chunking, batches, statistics."""

import math

from gear_control import DiscretePid
from gear_control.errors import LawError
from gear_control.law import StrutSample
from gear_control.laws import LawSetup, LawSpec, load_law
from gear_control.skyhook import CompensatedSkyhook
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.base.steps import step_time_ns
from gear_hil.sim.simulate import CHUNK_STEPS, SimConfig, simulate
from gear_sim import AirframePlant, OUTPUTS
import numpy as np
import pytest
from runway_gen import RunwayGenerator


def _cfg(**kw):
    base = {'duration_s': 5.0, 'settle_s': 1.0}
    base.update(kw)
    return from_mapping(SimConfig, base)


def test_active_run_follows_the_documented_step_order():
    # Sample s(t_k), run the PID, hold l_k over [t_k, t_k + dt): written out by hand.
    cfg = _cfg(duration_s=4.5, settle_s=0.5, mode='active')
    res = simulate(cfg, keep=True)
    n = cfg.n_steps
    runway = RunwayGenerator(cfg.runway, cfg.dt_s, cfg.plant.airframe.wheelbase_m)
    block = runway.generate(n)
    plant = AirframePlant(cfg.plant, cfg.dt_s)
    c = cfg.controller
    pids = [DiscretePid(p, cfg.dt_s) for p in (c.nose, c.left_main, c.right_main)]
    rows = np.empty((n, res.rows.shape[-1]))
    for k in range(n):
        s = plant.strut()[0]
        cmd = np.array([pid.update(s[i]) for i, pid in enumerate(pids)])
        plant.step(cmd, block.elevation_m[k], block.rate_m_per_s[k], record=rows[k])
    np.testing.assert_allclose(res.rows, rows, rtol=1e-12, atol=1e-18)
    assert n > CHUNK_STEPS  # the run crosses a chunk boundary
    sig = plant.outputs(rows[cfg.settle_steps:])
    assert res.rms()['bounce_accel'] == pytest.approx(
        np.sqrt(np.mean(sig['bounce_accel_m_per_s2'] ** 2)), rel=1e-12)
    assert res.rms()['strut_travel']['left_main'] == pytest.approx(
        np.sqrt(np.mean(sig['left_main_strut_m'] ** 2)), rel=1e-12)
    assert np.any(res.valve_command_m != 0.0)


def test_passive_mode_keeps_the_valves_neutral():
    res = simulate(_cfg(mode='passive'), keep=True)
    assert np.all(res.valve_command_m == 0.0)
    assert np.all(res.signals['nose_active_force_n'] == 0.0)
    assert res.rms()['active_force']['right_main'] == 0.0


def test_batch_member_equals_the_single_run_with_its_seed():
    cfg = _cfg(mode='active', runway={'seed': 3})
    batch = simulate(cfg, batch=3)
    for i in range(3):
        single = simulate(_cfg(mode='active', runway={'seed': 3 + i}))
        np.testing.assert_allclose(batch.moments.rms[i], single.moments.rms, rtol=1e-10)


def test_same_seed_same_result_and_another_seed_differs():
    a, b = simulate(_cfg()).rms(), simulate(_cfg()).rms()
    c = simulate(_cfg(runway={'seed': 1})).rms()
    assert a == b
    assert a['bounce_accel'] != c['bounce_accel']


def test_statistics_skip_the_settling_time():
    cfg = _cfg(duration_s=3.0, settle_s=2.0)
    res = simulate(cfg, keep=True)
    assert res.moments.count == cfg.n_steps - cfg.settle_steps
    tail = res.signals.values[cfg.settle_steps:]
    np.testing.assert_allclose(res.moments.rms, np.sqrt(np.mean(tail ** 2, axis=0)), rtol=1e-12)
    assert res.moments.rms.shape == (len(OUTPUTS),)


def test_progress_is_reported_per_chunk():
    seen = []
    simulate(_cfg(duration_s=10.0), progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (10000, 10000)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and len(seen) == 3


def test_signals_need_keep():
    with pytest.raises(ValueError, match='keep=True'):
        simulate(_cfg(duration_s=1.5)).signals


def test_settle_must_be_below_duration():
    with pytest.raises(ParameterError, match='settle_s'):
        _cfg(duration_s=2.0, settle_s=2.0)


def _law(name, data=None):
    spec = load_law(name)
    return LawSetup(spec, spec.params(data))


def test_the_pid_as_a_law_is_the_default_run_bit_for_bit():
    cfg = _cfg(mode='active')
    default, as_law = simulate(cfg, keep=True), simulate(cfg, keep=True, law=_law('pid'))
    assert np.array_equal(default.rows, as_law.rows)
    assert np.array_equal(default.valve_command_m, as_law.valve_command_m)


def test_a_law_run_follows_the_documented_step_order():
    # Sample s, sdot, the held Q and the attachment acceleration at t_k (as read from the
    # IMU topic: (a + g) - g), run the law, hold l_k over [t_k, t_k + dt): written out by
    # hand with one law per gear.
    cfg = _cfg(duration_s=1.0, settle_s=0.5)
    law = _law('compensated-skyhook')
    res = simulate(cfg, keep=True, law=law)
    runway = RunwayGenerator(cfg.runway, cfg.dt_s, cfg.plant.airframe.wheelbase_m)
    block = runway.generate(cfg.n_steps)
    plant = AirframePlant(cfg.plant, cfg.dt_s)
    laws = [CompensatedSkyhook(p, cfg.dt_s) for p in law.spec.per_gear(law.params)]
    rows = np.empty_like(res.rows)
    for k in range(cfg.n_steps):
        s, sd = plant.strut()
        q, acc = plant.active_force(), (plant.attachment_accel() + 9.80665) - 9.80665
        cmd = [lw.update(StrutSample(step_time_ns(k, cfg.dt_s), s[i], sd[i], q[i], acc[i]))
               for i, lw in enumerate(laws)]
        plant.step(np.array(cmd), block.elevation_m[k], block.rate_m_per_s[k], record=rows[k])
    np.testing.assert_allclose(res.rows, rows, rtol=1e-12, atol=1e-18)
    assert np.any(res.valve_command_m != 0.0)


def test_compensated_skyhook_makes_the_ride_better_where_the_pid_makes_it_worse():
    # Grade D at 18 m/s, two seeds, 10 s: the default law lowers bounce, pitch and roll
    # acceleration on every seed (docs/controllers.md has the 10-seed, 30 s figures).
    cfg = _cfg(duration_s=10.0, settle_s=2.0)
    passive = simulate(cfg.replace(mode='passive'), batch=2).rms(reduce=None)
    pid = simulate(cfg, batch=2).rms(reduce=None)
    law = simulate(cfg, batch=2, law=_law('compensated-skyhook')).rms(reduce=None)
    for key in ('bounce_accel', 'pitch_accel', 'roll_accel'):
        assert np.all(law[key] < 0.85 * passive[key]), key
    assert np.all(pid['bounce_accel'] > passive['bounce_accel'])


def test_a_law_batch_member_equals_the_single_run_with_its_seed():
    cfg = _cfg(runway={'seed': 3}, duration_s=2.0)
    batch = simulate(cfg, batch=2, law=_law('compensated-skyhook'))
    for i in range(2):
        single = simulate(_cfg(runway={'seed': 3 + i}, duration_s=2.0),
                          law=_law('compensated-skyhook'))
        np.testing.assert_allclose(batch.moments.rms[i], single.moments.rms, rtol=1e-10)


class _Failing:
    """A user's law that fails at its 100th sample."""

    needs_imu = False

    def __init__(self, params, dt_s):
        self.k = 0

    def reset(self):
        """Start again."""
        self.k = 0

    def update(self, sample):
        """Fail at the 100th sample."""
        self.k += 1
        if self.k == 100:
            raise KeyError('gain table')
        return 0.0


def test_a_failing_user_law_is_named_with_the_time():
    spec = LawSpec('my.mod:Failing', _Failing)
    with pytest.raises(LawError, match=r"controller 'my.mod:Failing' raised KeyError at "
                       r't = 0.099 s'):
        simulate(_cfg(), law=LawSetup(spec, spec.params()))


def test_a_law_needs_active_mode_to_act():
    res = simulate(_cfg(mode='passive'), keep=True, law=_law('compensated-skyhook'))
    assert np.all(res.valve_command_m == 0.0)


def test_cancelling_a_fraction_of_the_damping_is_a_softer_strut():
    # Theory: with c_sky = 0 and the valve unsaturated, Q = -rho cs sdot_k held over the
    # step is a strut damping of (1 - rho) cs, less a half-step lag (the difference is
    # first order in dt: 0.66 % at 1 ms, 0.37 % at 0.5 ms on bounce for this runway).
    base = {'duration_s': 10.0, 'settle_s': 2.0, 'runway': {'grade': 'C'},
            'plant': {'actuator': {'spool_limit_m': 0.01}}}
    cfg = from_mapping(SimConfig, {**base, 'mode': 'active'})
    gear = {'damping_fraction': 0.5, 'skyhook_damping_n_s_per_m': 0.0,
            'valve': {'spool_limit_m': 0.01}}
    law = _law('compensated-skyhook', {'nose': gear, 'left_main': gear, 'right_main': gear})
    res = simulate(cfg, keep=True, law=law)
    assert np.abs(res.valve_command_m).max() < 0.01  # never saturated
    af = cfg.plant.airframe
    soft = {g: getattr(af, g).replace(
        strut_damping_n_s_per_m=0.5 * getattr(af, g).strut_damping_n_s_per_m)
        for g in ('nose', 'left_main', 'right_main')}
    softer = cfg.replace(mode='passive', plant=cfg.plant.replace(airframe=af.replace(**soft)))
    law_rms, soft_rms = res.rms(), simulate(softer).rms()
    stock = simulate(cfg.replace(mode='passive')).rms()
    for key in ('bounce_accel', 'pitch_accel', 'roll_accel'):
        assert law_rms[key] == pytest.approx(soft_rms[key], rel=0.015), key
        assert abs(stock[key] / soft_rms[key] - 1.0) > 0.1, key  # a real change


class _NotANumber(_Failing):
    """A user's law that returns NaN at its 100th sample."""

    def update(self, sample):
        """Return NaN at the 100th sample."""
        self.k += 1
        return math.nan if self.k == 100 else 0.0


def test_a_law_returning_nan_is_stopped_with_its_name():
    spec = LawSpec('my.mod:NaN', _NotANumber)
    with pytest.raises(LawError, match=r"controller 'my.mod:NaN' returned a non-finite spool "
                       r'command at t = 0.099 s'):
        simulate(_cfg(), law=LawSetup(spec, spec.params()))


class _Refuses(_Failing):
    """A user's law that refuses its 100th sample as a measurement error."""

    def update(self, sample):
        """Refuse the 100th sample."""
        from gear_control.errors import MeasurementError
        self.k += 1
        if self.k == 100:
            raise MeasurementError('stroke sensor out of calibration')
        return 0.0


def test_a_law_refusing_a_good_sample_is_named_not_called_a_divergence():
    spec = LawSpec('my.mod:Refuses', _Refuses)
    with pytest.raises(LawError, match=r"controller 'my.mod:Refuses' refused the sample at "
                       r't = 0.099 s: stroke sensor out of calibration'):
        simulate(_cfg(), law=LawSetup(spec, spec.params()))


def test_a_laws_commands_are_clipped_to_the_plants_spool_travel():
    # The law's own valve model allows 5 mm; the plant's valve has 1 mm: offline clips as
    # the controller node does (command_limit_m).
    law = _law('compensated-skyhook', {'all_gears': {'valve': {'spool_limit_m': 0.005}}})
    res = simulate(_cfg(mode='active'), keep=True, law=law)
    assert np.abs(res.valve_command_m).max() == 0.001

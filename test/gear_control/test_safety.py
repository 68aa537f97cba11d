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

"""Tests of gear_control.safety: input checks, stale data, clock jumps and recovery."""

import math

from gear_control.params import ControllerParams, NOSE_GAINS, PidParams
from gear_control.pid import DiscretePid, PidLaw
from gear_control.safety import (BAD_SAMPLE, CLOCK_JUMP, DUPLICATE, end_of_run_step, FAULT_REPORT,
                                 IDLE, LAW_ERROR, OK, PERIODIC_REPORT, RECOVERING,
                                 RESUMED_REPORT, SafeController, SafetyParams, STALE,
                                 STALE_PERIODS)
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.contract.topics import SAFE_VALVE_M
import numpy as np
import pytest

DT = 0.001
MS = 1_000_000  # ns
NOSE = ControllerParams().nose
MAIN = ControllerParams().left_main


def stamp(k, dt=DT):
    """Stamp of step k, as the plant writes it."""
    return int(round(k * dt * 1e9))


def guard(params=NOSE, dt=DT, passive=False, **safety):
    """Return a SafeController over a fresh PID."""
    return SafeController(PidLaw(params, dt), SafetyParams(**safety), dt_s=dt,
                          limit_m=params.output_limit_m, passive=passive)


def feed(g, ks, values, t0_ns=0, period_ns=MS):
    """Feed samples (k, s) arriving one period apart; return the decisions."""
    return [g.sample(stamp(k), s, 0.0, t0_ns + i * period_ns)
            for i, (k, s) in enumerate(zip(ks, values))]


# ---------------------------------------------------------------- parameters

def test_defaults_and_the_timeout_in_effect():
    p = SafetyParams()
    assert (p.strut_timeout_s, p.strut_range_m, p.strut_rate_range_m_per_s,
            p.resume_after_samples) == (0.0, 0.5, 10.0, 3)
    assert p.timeout_s(0.001) == pytest.approx(STALE_PERIODS * 0.001) == 0.005
    assert p.timeout_s(0.002) == pytest.approx(0.010)
    assert SafetyParams(strut_timeout_s=0.02).timeout_s(0.001) == 0.02


@pytest.mark.parametrize('data, field', [
    ({'strut_timeout_s': -0.001}, 'strut_timeout_s'),
    ({'strut_timeout_s': 11.0}, 'strut_timeout_s'),
    ({'strut_range_m': 0.0}, 'strut_range_m'),
    ({'strut_rate_range_m_per_s': -1.0}, 'strut_rate_range_m_per_s'),
    ({'resume_after_samples': 0}, 'resume_after_samples'),
    ({'resume_after_samples': 2.5}, 'resume_after_samples'),
    ({'strut_range_m': 'wide'}, 'strut_range_m'),
    ({'strut_range_m': math.nan}, 'strut_range_m'),
    ({'ranges': 1.0}, 'ranges'),
])
def test_bad_parameters_name_the_field(data, field):
    with pytest.raises(ParameterError) as info:
        from_mapping(SafetyParams, data)
    assert info.value.field == field


def test_an_explicit_timeout_must_exceed_one_period():
    with pytest.raises(ParameterError) as info:
        guard(strut_timeout_s=0.001)
    assert info.value.field == 'strut_timeout_s' and 'dt_s' in str(info.value)
    assert guard(strut_timeout_s=0.0011).timeout_s == 0.0011
    assert guard(strut_timeout_s=0.0).timeout_s == pytest.approx(0.005)


def test_only_one_gears_law_is_guarded():
    bank = PidLaw.bank([NOSE, MAIN, MAIN], DT)
    with pytest.raises(TypeError, match='not a bank'):
        SafeController(bank, SafetyParams(), dt_s=DT, limit_m=0.001)
    with pytest.raises(TypeError, match='SafetyParams'):
        SafeController(PidLaw(NOSE, DT), {'strut_range_m': 1.0}, dt_s=DT, limit_m=0.001)
    with pytest.raises(TypeError, match='update'):
        SafeController(object(), SafetyParams(), dt_s=DT, limit_m=0.001)
    with pytest.raises(ValueError, match='limit_m'):
        SafeController(PidLaw(NOSE, DT), SafetyParams(), dt_s=DT, limit_m=0.0)


# ---------------------------------------------------------------- normal operation

def test_good_samples_are_answered_by_the_pid_with_their_own_stamps():
    g = guard(MAIN)
    ref = DiscretePid(MAIN, DT)
    s = [0.004 * math.sin(0.7 * k) for k in range(40)]
    out = feed(g, range(40), s)
    assert [d.condition for d in out] == [OK] * 40
    assert [d.stamp_ns for d in out] == [stamp(k) for k in range(40)]
    assert [d.command_m for d in out] == [ref.update(x) for x in s]
    assert not g.faulted and g.message == 'running'
    assert g.counters['answered'] == 40


def test_duplicates_equal_or_one_step_older_are_ignored():
    g = guard()
    feed(g, [0, 1, 2], [0.001, 0.002, 0.003])
    before = (g.law.pid.integrator_m, g.law.pid.output_m)
    for k in (2, 1):
        d = g.sample(stamp(k), 0.5, 0.0, 10 * MS)
        assert (d.condition, d.command_m, d.report) == (DUPLICATE, None, None)
    assert (g.law.pid.integrator_m, g.law.pid.output_m) == before
    assert g.counters['duplicates'] == 2 and not g.faulted


def test_passive_commands_the_safe_position_but_still_checks():
    g = guard(passive=True)
    out = feed(g, range(5), [0.003] * 5)
    assert [d.command_m for d in out] == [SAFE_VALVE_M] * 5
    d = g.sample(stamp(5), math.nan, 0.0, 6 * MS)
    assert d.condition == BAD_SAMPLE and d.report == FAULT_REPORT and g.faulted


def test_the_periodic_status_comes_once_a_second_of_samples():
    g = guard()
    out = feed(g, range(2500), [0.0] * 2500)
    due = [i for i, d in enumerate(out) if d.report == PERIODIC_REPORT]
    assert due == [999, 1999]


# ---------------------------------------------------------------- bad samples

@pytest.mark.parametrize('s, s_dot', [
    (math.nan, 0.0), (0.0, math.nan), (math.inf, 0.0), (-math.inf, 0.0), (0.0, math.inf),
    (0.5001, 0.0), (-0.6, 0.0), (0.0, 10.5), (0.0, -11.0), (1e308, -1e308),
])
def test_a_bad_sample_is_answered_with_the_safe_position_and_resets(s, s_dot):
    g = guard(MAIN)
    feed(g, range(10), [0.0005] * 10)
    assert g.law.pid.integrator_m != 0.0
    d = g.sample(stamp(10), s, s_dot, 10 * MS)
    assert (d.condition, d.command_m, d.stamp_ns, d.report) == (
        BAD_SAMPLE, SAFE_VALVE_M, stamp(10), FAULT_REPORT)
    assert g.law.pid.integrator_m == 0.0 and g.law.pid.output_m == 0.0
    assert g.faulted and g.fault == BAD_SAMPLE and g.message.startswith('bad_sample: ')
    assert g.counters['bad_samples'] == 1 and g.counters['answered'] == 11


def test_limits_are_inclusive_and_configurable():
    g = guard(strut_range_m=0.01, strut_rate_range_m_per_s=0.2)
    assert g.sample(stamp(0), 0.01, -0.2, 0).condition == OK
    assert g.sample(stamp(1), 0.0101, 0.0, MS).condition == BAD_SAMPLE
    assert g.sample(stamp(2), 0.0, 0.21, 2 * MS).condition == BAD_SAMPLE
    assert g.counters['bad_samples'] == 2


def test_a_repeated_fault_reports_once_and_counts_each():
    g = guard()
    out = feed(g, range(6), [0.001, math.nan, math.nan, math.nan, 0.001, math.inf])
    assert [d.report for d in out] == [None, FAULT_REPORT, None, None, None, None]
    assert g.counters['bad_samples'] == 4


def test_resume_after_n_good_samples_and_the_first_command_does_not_kick():
    # The nose gear: a strong filtered derivative (c = kd (1 - a) / h = 0.82).
    g = guard(NOSE, resume_after_samples=3)
    feed(g, range(20), [0.0] * 20)
    assert g.sample(stamp(20), math.nan, 0.0, 20 * MS).report == FAULT_REPORT
    out = feed(g, range(21, 25), [0.001, 0.001, 0.001, 0.001], t0_ns=21 * MS)
    assert [d.condition for d in out] == [RECOVERING, RECOVERING, OK, OK]
    assert [d.report for d in out] == [None, None, RESUMED_REPORT, None]
    assert [d.command_m for d in out[:2]] == [SAFE_VALVE_M] * 2
    fresh = DiscretePid(NOSE, DT)
    assert out[2].command_m == fresh.update(0.001)
    assert out[2].command_m == pytest.approx(NOSE_GAINS.kp * -0.001, rel=1e-12)
    assert out[3].command_m == fresh.update(0.001)
    # Without the reset, the derivative of the 0 -> 1 mm step (and the old state) shows.
    kicked = DiscretePid(NOSE, DT)
    for _ in range(20):
        kicked.update(0.0)
    assert abs(kicked.update(0.001)) > 5 * abs(out[2].command_m)
    assert not g.faulted and g.counters['resumed'] == 1 and g.message == 'running'


def test_a_fault_while_recovering_starts_the_count_again():
    g = guard(resume_after_samples=2)
    out = feed(g, range(6), [0.0, math.nan, 0.001, math.nan, 0.001, 0.001])
    assert [d.condition for d in out] == [OK, BAD_SAMPLE, RECOVERING, BAD_SAMPLE,
                                          RECOVERING, OK]
    assert g.counters['resumed'] == 1


def test_resume_after_one_sample_answers_it_with_the_pid():
    g = guard(MAIN, resume_after_samples=1)
    out = feed(g, range(3), [math.nan, 0.002, 0.002])
    assert [d.condition for d in out] == [BAD_SAMPLE, OK, OK]
    fresh = DiscretePid(MAIN, DT)
    assert [d.command_m for d in out[1:]] == [fresh.update(0.002), fresh.update(0.002)]


# ---------------------------------------------------------------- clock jumps

def test_a_backward_jump_follows_the_new_timeline():
    g = guard(MAIN)
    feed(g, range(1000, 1050), [0.002] * 50)
    d = g.sample(stamp(3), 0.002, 0.0, 60 * MS)     # a restarted plant, from t = 3 ms
    assert (d.condition, d.command_m, d.stamp_ns, d.report) == (
        CLOCK_JUMP, SAFE_VALVE_M, stamp(3), FAULT_REPORT)
    assert g.law.pid.integrator_m == 0.0 and g.counters['clock_jumps'] == 1
    assert 'jumped from 1.049 s to 0.003 s' in g.message
    out = feed(g, range(4, 10), [0.002] * 6, t0_ns=61 * MS)
    assert [d.condition for d in out] == [RECOVERING, RECOVERING] + [OK] * 4
    assert [d.stamp_ns for d in out] == [stamp(k) for k in range(4, 10)]
    fresh = DiscretePid(MAIN, DT)
    assert [d.command_m for d in out[2:]] == [fresh.update(0.002) for _ in range(4)]
    assert g.counters['duplicates'] == 0


def test_two_steps_back_is_a_jump_one_step_is_a_duplicate():
    g = guard()
    feed(g, [10], [0.0])
    assert g.sample(stamp(9), 0.0, 0.0, MS).condition == DUPLICATE
    assert g.sample(stamp(8), 0.0, 0.0, 2 * MS).condition == CLOCK_JUMP


def test_a_forward_jump_beyond_the_timeout_resets_and_answers_safe():
    g = guard(MAIN)                                  # timeout 5 periods
    feed(g, range(10), [0.003] * 10)
    assert g.sample(stamp(14), 0.003, 0.0, 10 * MS).condition == OK       # 5 steps: fine
    d = g.sample(stamp(20), 0.003, 0.0, 11 * MS)                          # 6 steps: a jump
    assert (d.condition, d.command_m, d.stamp_ns, d.report) == (
        CLOCK_JUMP, SAFE_VALVE_M, stamp(20), FAULT_REPORT)
    assert g.law.pid.integrator_m == 0.0 and g.counters['clock_jumps'] == 1
    g2 = guard(MAIN, strut_timeout_s=0.02)
    feed(g2, [0], [0.0])
    assert g2.sample(stamp(20), 0.0, 0.0, MS).condition == OK
    assert g2.sample(stamp(41), 0.0, 0.0, 2 * MS).condition == CLOCK_JUMP


# ---------------------------------------------------------------- stale data

def test_nothing_is_stale_before_the_first_sample():
    g = guard()
    d = g.check(10**12)
    assert (d.condition, d.command_m, d.report) == (IDLE, None, None)


def test_stale_data_commands_safe_positions_stamped_ahead_of_the_last_sample():
    g = guard(MAIN)
    feed(g, range(100), [0.003] * 100)              # last sample k = 99 arrives at 99 ms
    last = 99 * MS
    assert g.check(last + 5 * MS).condition == IDLE  # exactly the timeout: not yet
    d = g.check(last + 5 * MS + 1)
    assert (d.condition, d.command_m, d.stamp_ns, d.report) == (
        STALE, SAFE_VALVE_M, stamp(104), FAULT_REPORT)
    assert g.faulted and g.fault == STALE and g.law.pid.integrator_m == 0.0
    assert g.message.startswith('stale: no strut sample for 5.0 ms')
    d2 = g.check(last + 7_600_000)
    assert (d2.command_m, d2.stamp_ns, d2.report) == (SAFE_VALVE_M, stamp(106), None)
    assert g.check(last + 7_900_000).command_m is None   # same step: nothing newer to say
    assert g.counters['stale'] == 1
    # Still stale a second later: the periodic status, the count stays one episode.
    d3 = g.check(last + 5 * MS + 1 + 1_000_000_000)
    assert d3.report == PERIODIC_REPORT and d3.stamp_ns == stamp(99 + 1005)
    assert g.counters['stale'] == 1


def test_stale_then_good_samples_resume():
    g = guard(MAIN, resume_after_samples=2)
    feed(g, range(10), [0.001] * 10)
    assert g.check(30 * MS).report == FAULT_REPORT
    out = feed(g, range(10, 13), [0.001] * 3, t0_ns=31 * MS)     # the plant was paused
    assert [d.condition for d in out] == [RECOVERING, OK, OK]
    assert out[1].report == RESUMED_REPORT and g.counters['resumed'] == 1
    assert g.check(34 * MS).condition == IDLE


def test_a_new_fault_kind_reports_again():
    g = guard()
    feed(g, range(3), [0.0, math.nan, math.nan])
    assert g.fault == BAD_SAMPLE
    d = g.check(2 * MS + 6 * MS)
    assert d.report == FAULT_REPORT and g.fault == STALE and g.counters['stale'] == 1


def test_a_backward_jump_restarts_the_stale_stamps_from_the_new_timeline():
    g = guard()
    feed(g, range(500, 503), [0.0] * 3)
    assert g.check(2 * MS + 10 * MS).stamp_ns == stamp(512)
    g.sample(stamp(0), 0.0, 0.0, 20 * MS)
    d = g.check(20 * MS + 6 * MS)
    assert (d.condition, d.command_m, d.stamp_ns) == (STALE, SAFE_VALVE_M, stamp(6))


def test_the_end_of_the_run_disarms_the_stale_check_for_that_run():
    g = guard()
    feed(g, range(3), [0.0] * 3)
    g.end_of_data(3)                                  # samples 0 .. 2 were the run
    assert g.check(10**10).condition == IDLE and not g.faulted
    g.sample(stamp(3), 0.0, 0.0, 10**10)              # beyond the run: armed again
    assert g.check(10**10 + 6 * MS).condition == STALE


def test_the_end_of_the_run_may_come_before_its_last_sample():
    g = guard()
    feed(g, range(2), [0.0] * 2)
    g.end_of_data(3)
    g.sample(stamp(2), 0.0, 0.0, 2 * MS)
    assert g.check(10**10).condition == IDLE


def test_a_new_run_after_the_end_arms_the_stale_check():
    g = guard()
    feed(g, range(100), [0.0] * 100)
    g.end_of_data(100)
    assert g.sample(stamp(0), 0.0, 0.0, 100 * MS).condition == CLOCK_JUMP
    assert g.check(106 * MS).condition == STALE


def test_end_of_run_step_matches_the_plants_last_status_only():
    last = {'step': '3000', 'steps_total': '3000'}
    assert end_of_run_step('plant_node: step loop', last) == 3000
    assert end_of_run_step('rig_bridge: step loop', last) == 3000  # any node's name
    early = {'step': '1000', 'steps_total': '3000'}
    assert end_of_run_step('plant_node: step loop', early) is None
    assert end_of_run_step('plant_node: step loop', {}) is None
    assert end_of_run_step('plant_node: step loop', {'step': 'x', 'steps_total': 'x'}) is None
    assert end_of_run_step('runway_node', last) is None
    assert end_of_run_step('plant_node', last) is None  # not diagnostic_updater's form


# ---------------------------------------------------------------- output limits

def test_limit_clips_and_replaces_non_finite_values():
    g = guard(MAIN)
    lim = MAIN.output_limit_m
    assert [g.limit(v) for v in (math.nan, math.inf, -math.inf, 1.0, -1.0, 0.0002)] == [
        SAFE_VALVE_M, SAFE_VALVE_M, SAFE_VALVE_M, lim, -lim, 0.0002]


@pytest.mark.parametrize('params', [NOSE, MAIN, PidParams(output_limit_m=0.0005)])
def test_random_inputs_never_give_a_command_beyond_the_valve_limit(params):
    rng = np.random.default_rng(5)
    g = guard(params, resume_after_samples=2)
    lim = params.output_limit_m
    specials = np.array([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.4999, -0.4999])
    k, now = 0, 0
    seen = set()
    for _ in range(4000):
        r = rng.random()
        if r < 0.1:
            s = rng.choice(specials)
        elif r < 0.5:
            s = rng.normal(0.0, 0.05)
        else:
            s = rng.normal(0.0, 0.003)
        s_dot = rng.choice(specials) if rng.random() < 0.05 else rng.normal(0.0, 1.0)
        jump = rng.random()
        k = (k - int(rng.integers(2, 500)) if jump < 0.02 else
             k + int(rng.integers(6, 500)) if jump < 0.04 else k + int(rng.integers(0, 3)))
        now += int(rng.integers(0, 4 * MS))
        for d in (g.sample(stamp(k), float(s), float(s_dot), now),
                  g.check(now + int(rng.integers(0, 8 * MS)))):
            seen.add(d.condition)
            if d.command_m is not None:
                assert math.isfinite(d.command_m) and abs(d.command_m) <= lim
                if d.condition != OK:
                    assert d.command_m == SAFE_VALVE_M
    assert {OK, DUPLICATE, RECOVERING, STALE, BAD_SAMPLE, CLOCK_JUMP, IDLE} <= seen
    c = g.counters
    assert min(c['stale'], c['bad_samples'], c['clock_jumps'], c['resumed']) > 0


def test_status_values_carry_the_counters_and_the_fault():
    g = guard()
    feed(g, range(3), [0.0, math.nan, 0.0])
    v = g.status_values()
    assert v['fault'] == BAD_SAMPLE and v['bad_samples'] == 1 and v['answered'] == 3
    assert set(v) >= {'answered', 'duplicates', 'stale', 'bad_samples', 'clock_jumps',
                      'resumed', 'saturated'}


# ---------------------------------------------------------------- any law

class _Flaky:
    """A law that raises while ``broken`` and otherwise commands 0.1 mm per m/s of rate."""

    needs_imu = False

    def __init__(self):
        self.broken, self.resets, self.seen = False, 0, []

    def reset(self):
        """Count the resets."""
        self.resets += 1

    def update(self, sample):
        """Fail or answer."""
        self.seen.append(sample)
        if self.broken:
            raise ZeroDivisionError('gain table\nrow 3')
        return 1e-4 * sample.stroke_rate_m_per_s


def test_every_law_gets_the_whole_sample_and_its_failures_are_faults():
    law = _Flaky()
    g = SafeController(law, SafetyParams(), dt_s=DT, limit_m=0.0005)
    d = g.sample(stamp(0), 0.001, 2.0, 0, force_n=150.0, accel_m_per_s2=-0.5)
    assert d.condition == OK and d.command_m == pytest.approx(2e-4)
    assert (law.seen[0].stamp_ns, law.seen[0].stroke_m, law.seen[0].stroke_rate_m_per_s,
            law.seen[0].active_force_n, law.seen[0].attachment_accel_m_per_s2) == (
        0, 0.001, 2.0, 150.0, -0.5)
    assert g.sample(stamp(1), 0.0, 9.0, MS).command_m == 0.0005  # clipped to limit_m
    law.broken = True
    d = g.sample(stamp(2), 0.0, 1.0, 2 * MS)
    assert d.condition == LAW_ERROR and d.command_m == SAFE_VALVE_M and d.report == 'fault'
    assert g.message == 'law_error: ZeroDivisionError: gain table row 3'  # one line
    assert g.counters['law_errors'] == 1 and law.resets >= 1
    law.broken = False
    conditions = [g.sample(stamp(k), 0.0, 1.0, k * MS).condition for k in range(3, 6)]
    assert conditions == [RECOVERING, RECOVERING, OK] and not g.faulted
    assert g.status_values()['saturated'] is False  # a law without terms()


class _BadHousekeeping(_Flaky):
    """A law whose reset() and terms() raise."""

    def reset(self):
        """Fail."""
        raise RuntimeError('cannot reset')

    def terms(self):
        """Fail."""
        raise RuntimeError('no terms')


def test_a_law_whose_reset_and_terms_raise_never_stops_the_controller():
    law = _BadHousekeeping()
    g = SafeController(law, SafetyParams(), dt_s=DT, limit_m=0.0005)
    law.broken = True
    d = g.sample(stamp(0), 0.0, 1.0, 0)
    assert d.condition == LAW_ERROR and d.command_m == SAFE_VALVE_M
    assert 'reset raised RuntimeError: cannot reset' in g.message
    assert g.counters['law_errors'] == 2  # the update and the reset
    assert g.status_values()['saturated'] is False


def test_a_law_that_needs_the_imu_gets_no_sample_without_it_a_bad_sample_instead():
    law = _Flaky()
    law.needs_imu = True
    g = SafeController(law, SafetyParams(resume_after_samples=2), dt_s=DT, limit_m=0.001)
    assert g.needs_imu
    d = g.sample(stamp(0), 0.001, 2.0, 0, force_n=0.0)  # accel NaN: no IMU sample
    assert (d.condition, d.command_m, d.report) == (BAD_SAMPLE, SAFE_VALVE_M, 'fault')
    assert 'no IMU sample of this stamp' in g.message and law.seen == []
    assert g.counters['bad_samples'] == 1
    d = g.sample(stamp(1), float('nan'), 2.0, MS, accel_m_per_s2=float('nan'))
    assert d.condition == BAD_SAMPLE and g.counters['bad_samples'] == 2  # counted once
    for k in (2, 3):
        d = g.sample(stamp(k), 0.001, 2.0, k * MS, accel_m_per_s2=0.5)
    assert d.condition == OK and law.seen[-1].attachment_accel_m_per_s2 == 0.5
    # A law without the IMU takes NaN as it is.
    other = SafeController(_Flaky(), SafetyParams(), dt_s=DT, limit_m=0.001)
    assert not other.needs_imu and other.sample(stamp(0), 0.001, 2.0, 0).condition == OK

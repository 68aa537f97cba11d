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

"""Tests of gear_hil.nodes.telemetry.TimingTelemetry: jitter, late/missed steps, command age."""

import math

from gear_hil.nodes.telemetry import JITTER_BIN_S, JITTER_BINS, TimingTelemetry
import numpy as np
import pytest

DT = 0.001
BASE_KEYS = {'steps', 'late_steps', 'missed_steps', 'late_fraction', 'command_age_p50_steps',
             'command_age_p99_steps', 'command_age_max_steps', 'stale_runway_steps',
             'overrun_steps'}
PERIOD_KEYS = {'period_mean_s', 'jitter_p50_s', 'jitter_p99_s', 'jitter_max_s'}


def _telemetry(periods=(), ages=(), dt=DT):
    tel = TimingTelemetry(dt)
    for p in periods:
        tel.add_period(p)
    for a in ages:
        tel.add_command_age(a)
    return tel


def test_empty_summary_is_safe_and_all_zero():
    out = TimingTelemetry(DT).summary()
    assert set(out) == BASE_KEYS
    assert all(v == 0.0 and isinstance(v, float) for v in out.values())


def test_recording_counts_without_keeping_every_sample():
    tel = _telemetry([0.001, 0.0011, 0.031], [0, 3, 3])
    assert tel.dt_s == DT and tel.n_periods == 3
    assert tel.jitter_counts[0] == 1  # 0 us
    assert tel.jitter_counts[99:101].sum() == 1  # 100 us, within the float's rounding
    assert tel.jitter_beyond_s == [pytest.approx(0.030)]  # 30,000 us: beyond the bins, exact
    assert tel.jitter_counts.sum() == 2 and len(tel.jitter_counts) == JITTER_BINS
    assert tel.age_counts == {0: 1, 3: 2}
    assert tel.stale_runway == 0


def test_jitter_percentiles_of_known_jitter():
    # jitter i us for i = 0..99, early and late alternately; none is a late step
    periods = [DT + (-1) ** i * i * 1e-6 for i in range(100)]
    out = _telemetry(periods).summary()
    assert set(out) == BASE_KEYS | PERIOD_KEYS
    assert out['steps'] == 101.0  # n periods lie between n + 1 steps
    # linear-interpolated percentiles of 0, 1, ..., 99 us: 49.5 and 98.01 us, to the
    # microsecond below (a jitter of i us may round into bin i - 1); the maximum is exact
    assert 48.5e-6 - 1e-12 <= out['jitter_p50_s'] <= 49.5e-6 + 1e-12
    assert 97.01e-6 - 1e-12 <= out['jitter_p99_s'] <= 98.01e-6 + 1e-12
    assert out['jitter_max_s'] == pytest.approx(99e-6, abs=1e-12)
    assert out['period_mean_s'] == pytest.approx(math.fsum(periods) / 100, rel=1e-12)
    assert out['period_mean_s'] == pytest.approx(DT - 0.5e-6, abs=1e-12)  # 50 pairs of -1 us
    assert (out['late_steps'], out['missed_steps'], out['late_fraction']) == (0.0, 0.0, 0.0)


def test_constant_period_has_no_jitter():
    out = _telemetry([DT] * 10).summary()
    assert out['jitter_p50_s'] == out['jitter_p99_s'] == out['jitter_max_s'] == 0.0
    assert out['period_mean_s'] == pytest.approx(DT, rel=1e-15)
    assert out['steps'] == 11.0


def test_late_and_missed_steps():
    factors = [1.0, 0.5, 1.49, 1.51, 2.0, 3.0, 4.2, 10.0]
    out = _telemetry([f * DT for f in factors]).summary()
    # late: period > 1.5 dt -> 1.51, 2, 3, 4.2, 10
    assert out['late_steps'] == 5.0
    # missed: whole periods beyond the first of each late gap: 0 + 1 + 2 + 3 + 9
    assert out['missed_steps'] == 15.0
    assert out['late_fraction'] == pytest.approx(5 / 8)
    assert out['steps'] == 9.0
    assert out['jitter_max_s'] == pytest.approx(9 * DT, rel=1e-12)
    # jitter / dt sorted: 0, 0.49, 0.5, 0.51, 1, 2, 3.2, 9 -> median (0.51 + 1) / 2
    assert out['jitter_p50_s'] == pytest.approx(0.755 * DT, abs=JITTER_BIN_S)


def test_early_steps_are_jitter_but_never_late():
    out = _telemetry([0.2 * DT, 0.9 * DT]).summary()
    assert out['late_steps'] == out['missed_steps'] == 0.0
    assert out['jitter_max_s'] == pytest.approx(0.8 * DT, rel=1e-12)


@pytest.mark.parametrize('dt', [0.001, 0.002, 0.0005])
@pytest.mark.parametrize('gap, missed', [(2, 1), (3, 2), (5, 4), (7, 6), (2.5, 1)])
def test_one_gap_of_whole_periods(dt, gap, missed):
    out = _telemetry([dt, gap * dt, dt], dt=dt).summary()
    assert out['late_steps'] == 1.0
    assert out['missed_steps'] == float(missed)
    assert out['late_fraction'] == pytest.approx(1 / 3)


def test_command_age_statistics():
    ages = [0] * 50 + [1] * 45 + [5] * 4 + [9]
    out = _telemetry([DT], ages).summary()
    # sorted: index 49 is 0 and 50 is 1 -> p50 0.5; index 98 is 5 and 99 is 9 -> p99 5.04
    assert out['command_age_p50_steps'] == pytest.approx(0.5)
    assert out['command_age_p99_steps'] == pytest.approx(5.04)
    assert out['command_age_max_steps'] == 9.0


def test_command_ages_without_periods():
    out = _telemetry(ages=[3, 1, 2]).summary()
    assert set(out) == BASE_KEYS
    assert out['steps'] == 0.0
    assert out['command_age_p50_steps'] == 2.0
    assert out['command_age_max_steps'] == 3.0


def test_command_ages_are_whole_steps():
    tel = _telemetry(ages=[2.0, True, 4])
    assert tel.age_counts == {2: 1, 1: 1, 4: 1}
    assert all(type(a) is int for a in tel.age_counts)


def test_stale_runway_passes_through():
    tel = _telemetry([DT, DT])
    tel.stale_runway = 7
    assert tel.summary()['stale_runway_steps'] == 7.0


def test_overrun_steps_pass_through():
    tel = _telemetry([DT, 3 * DT, 0.0, 0.0])
    tel.overrun_steps = 2
    out = tel.summary()
    assert out['overrun_steps'] == 2.0
    assert (out['late_steps'], out['missed_steps']) == (1.0, 2.0)


def test_summary_does_not_consume_the_data():
    tel = _telemetry([DT, 2 * DT], [1, 2])
    first = tel.summary()
    assert tel.summary() == first
    tel.add_period(3 * DT)
    assert tel.summary()['missed_steps'] == first['missed_steps'] + 2


def test_tick_records_the_period_since_the_previous_tick():
    t = TimingTelemetry(DT)
    for now in (10.0, 10.001, 10.0035):
        t.tick(now)
    assert t.n_periods == 2 and t.period_sum_s == pytest.approx(0.0035)
    assert t.late_steps == 1 and t.missed_steps == 1  # 2.5 dt


def test_add_inputs_records_age_and_held_runway():
    t = TimingTelemetry(DT)
    t.add_inputs(3, True)
    t.add_inputs(1, False)
    assert t.age_counts == {3: 1, 1: 1} and t.stale_runway == 1


@pytest.mark.parametrize('seed', range(5))
def test_summary_agrees_with_numpy_on_the_raw_samples(seed):
    # The histogram's figures against numpy.percentile of every sample: exact counts,
    # means and maxima, jitter percentiles to the microsecond below, exact age percentiles.
    rng = np.random.default_rng(seed)
    periods = DT + rng.normal(0.0, 200e-6, 5000) + rng.exponential(1e-4, 5000)
    periods[rng.integers(0, 5000, 20)] = rng.uniform(2 * DT, 40 * DT, 20)  # some gaps
    ages = rng.poisson(1.5, 5000)
    out = _telemetry(periods, ages).summary()
    jitter = np.abs(periods - DT)
    for q in (50, 99):
        exact = np.percentile(jitter, q)
        assert exact - JITTER_BIN_S - 1e-12 <= out[f'jitter_p{q}_s'] <= exact + 1e-12, q
        assert out[f'command_age_p{q}_steps'] == pytest.approx(np.percentile(ages, q), abs=1e-12)
    assert out['jitter_max_s'] == jitter.max()
    assert out['period_mean_s'] == pytest.approx(periods.mean(), rel=1e-12)
    late = periods > 1.5 * DT
    assert out['late_steps'] == late.sum()
    assert out['missed_steps'] == np.maximum(np.floor(periods / DT) - 1, 0)[late].sum()
    assert out['command_age_max_steps'] == ages.max()


def test_finish_message_in_both_modes():
    from gear_hil.nodes.telemetry import finish_message

    assert finish_message(500, 1.25) == 'finished 500 steps in 1.250 s (real time)'
    msg = finish_message(1000, 2.0, [100e-6] * 99 + [900e-6])
    assert msg.startswith('finished 1000 steps in 2.000 s (500 steps/s; round trip p50 100 us')
    assert 'p99' in msg
    assert 'p50 0 us' in finish_message(1, 1.0, [])


def test_percentiles_among_the_jitters_beyond_the_histogram():
    # Half the periods jitter beyond the bins (kept exactly): the median falls between a
    # binned value and an exact one, the p99 among the exact ones.
    periods = [DT + 5e-6] * 50 + [DT + 0.03 + i * 1e-3 for i in range(50)]
    out = _telemetry(periods).summary()
    jitter = np.abs(np.array(periods) - DT)
    assert out['jitter_p50_s'] == pytest.approx(np.percentile(jitter, 50), abs=JITTER_BIN_S)
    assert out['jitter_p99_s'] == pytest.approx(np.percentile(jitter, 99), rel=1e-12)
    assert out['jitter_max_s'] == jitter.max() and type(out['jitter_p99_s']) is float


def test_one_period():
    out = _telemetry([DT + 3e-6]).summary()
    jitter = (DT + 3e-6) - DT  # 3 us, or a hair below it in floating point
    assert out['jitter_p50_s'] == out['jitter_p99_s']
    assert jitter - JITTER_BIN_S <= out['jitter_p50_s'] <= jitter
    assert out['jitter_max_s'] == jitter and out['steps'] == 2.0

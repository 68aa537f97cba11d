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

"""Tests of gear_hil.analysis.iso2631: Wk and We against the standard's tables; ride metrics."""

import math

from gear_hil.analysis.iso2631 import (analog_response, comfort, digital_sos, WE, weigh, Weighting,
                                       WK)
import numpy as np
import pytest
from scipy import signal

# ISO 2631-1:1997 Table 3 (Wk) and Table 4 (We): weighting factor x 1000 at the nominal
# one-third-octave centre frequencies. Wk 0.1-80 Hz and We 0.1-80 Hz as restated in a
# public ISO2631Analyzer script ("Exact frequency weightings from ISO 2631-1 Tables 3 and
# 4"); Wk 100-400 Hz from a public script quoting "ISO2631 Tabela 3" (both found with the
# code search of this project's tooling). The standard tabulates We only to 80 Hz there.
FREQ_HZ = ['0.1', '0.125', '0.16', '0.2', '0.25', '0.315', '0.4', '0.5', '0.63', '0.8', '1',
           '1.25', '1.6', '2', '2.5', '3.15', '4', '5', '6.3', '8', '10', '12.5', '16', '20',
           '25', '31.5', '40', '50', '63', '80', '100', '125', '160', '200', '250', '315',
           '400']
WK_X1000 = ['31.2', '48.6', '79.0', '121', '182', '263', '352', '418', '459', '477', '482',
            '484', '494', '531', '631', '804', '967', '1039', '1054', '1036', '988', '902',
            '768', '636', '513', '405', '314', '246', '186', '132', '88.7', '54.0', '28.5',
            '15.2', '7.9', '3.98', '1.95']
WE_X1000 = ['62.5', '97.5', '159', '245', '368', '536', '723', '862', '939', '941', '880',
            '772', '632', '512', '409', '323', '253', '202', '160', '125', '100', '80.1',
            '62.5', '50.0', '39.9', '31.6', '24.7', '19.4', '14.8', '10.5']
TABLES = {'Wk': (WK, WK_X1000), 'We': (WE, WE_X1000)}


def _table(name):
    """(frequencies, values, tolerance): half a unit in the last printed digit, + 0.1 %.

    The table's values are the analog definition rounded to 3 significant figures, so the
    exact response lies within half a unit of the last digit. The 0.1 % covers the rounding
    of the standard's own constants (f5 = 2.37 Hz, Q4 = 0.63, ...).
    """
    _, values = TABLES[name]
    f = np.array([float(v) for v in FREQ_HZ[:len(values)]])
    w = np.array([float(v) for v in values]) / 1000.0
    half_unit = np.array([0.5 * 10.0 ** -len(v.partition('.')[2]) for v in values]) / 1000.0
    return f, w, half_unit + 1e-3 * w


@pytest.mark.parametrize('name', ['Wk', 'We'])
def test_analog_definition_matches_the_tabulated_factors(name):
    weighting, _ = TABLES[name]
    f, w, tol = _table(name)
    got = np.abs(analog_response(weighting, f))
    assert np.all(np.abs(got - w) <= tol), np.round((got / w - 1) * 100, 3)
    # and the tolerance is tight: at most 0.75 % of the value (Wk's 7.9 at 250 Hz has two
    # digits); the largest actual deviation is 0.36 % (We at 8 Hz)
    assert np.max(tol / w) < 7.5e-3
    assert np.max(np.abs(got / w - 1.0)) < 4e-3


@pytest.mark.parametrize('name', ['Wk', 'We'])
def test_digital_filter_at_20_khz_matches_the_table_to_400_hz(name):
    weighting, _ = TABLES[name]
    f, w, tol = _table(name)
    _, h = signal.sosfreqz(digital_sos(weighting, 20_000.0), worN=f, fs=20_000.0)
    # pre-warped bilinear: 0.5 % more than the analog tolerance covers the frequency
    # compression, (pi f / fs)^2 / 3 per unit of slope, 0.4 % at 400 Hz
    assert np.all(np.abs(np.abs(h) - w) <= tol + 5e-3 * w)


@pytest.mark.parametrize('name', ['Wk', 'We'])
def test_digital_filter_at_1_khz_follows_the_analog_definition_below_fs_over_16(name):
    weighting, _ = TABLES[name]
    f = np.array([float(v) for v in FREQ_HZ])
    _, h = signal.sosfreqz(digital_sos(weighting, 1000.0), worN=f, fs=1000.0)
    ratio = np.abs(h) / np.abs(analog_response(weighting, f))
    low = f <= 63.0
    assert np.max(np.abs(ratio[low] - 1.0)) < 8e-3  # measured 0.75 % at 63 Hz (Wk, We)
    assert abs(ratio[f == 80.0][0] - 1.0) < 1.5e-2  # 1.4 % low at 80 Hz
    assert np.all(ratio[f > 80.0] < 1.0)  # the bilinear map squeezes infinity into Nyquist


def test_corner_frequencies_are_exact_after_prewarping():
    # the 100 Hz band-limiting low pass alone, at 250 Hz sampling: -3 dB exactly at f2
    lp = Weighting('lp', 1e-3, 100.0)
    _, h = signal.sosfreqz(digital_sos(lp, 250.0), worN=[100.0], fs=250.0)
    assert abs(h[0]) == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-9)
    assert abs(analog_response(lp, 100.0)) == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-6)


def test_wk_step_is_half_below_and_one_above():
    assert abs(analog_response(WK, 1.0)) == pytest.approx(0.482, abs=5e-4)
    step = Weighting('step', 1e-6, 1e6, f5_hz=2.37, q5=0.91, f6_hz=3.35, q6=0.91)
    assert abs(analog_response(step, 1e-3)) == pytest.approx((2.37 / 3.35) ** 2, rel=1e-6)
    assert abs(analog_response(step, 1e3)) == pytest.approx(1.0, rel=1e-4)


def _sine(freq_hz, amp, seconds, fs=1000.0):
    t = np.arange(int(round(seconds * fs))) / fs
    return amp * np.sin(2.0 * np.pi * freq_hz * t)


def test_ride_metrics_of_a_sine_by_hand():
    fs, f, amp = 1000.0, 8.0, 2.0
    x = _sine(f, amp, 30.0, fs)
    skip = 10_000  # 10 s: the 0.4 Hz high pass has settled to 1e-8
    res = comfort(x, fs, WK, skip=skip)
    gain = abs(signal.sosfreqz(digital_sos(WK, fs), worN=[f], fs=fs)[1][0])
    aw = amp * gain  # steady-state amplitude of the weighted sine
    assert res.weighting == 'Wk' and res.duration_s == pytest.approx(20.0)
    assert res.rms == pytest.approx(aw / math.sqrt(2.0), rel=1e-6)
    # VDV of a sine over whole periods: (aw^4 * 3/8 * T)^(1/4)
    assert res.vdv == pytest.approx((aw ** 4 * 3.0 / 8.0 * 20.0) ** 0.25, rel=1e-6)
    # 1 s holds 8 whole periods: every running r.m.s. is aw / sqrt(2)
    assert res.mtvv == pytest.approx(aw / math.sqrt(2.0), rel=1e-6)
    assert res.peak == pytest.approx(aw, rel=1e-3) and res.crest == pytest.approx(
        math.sqrt(2.0), rel=1e-3)
    assert gain == pytest.approx(1.036, abs=2e-3)  # Table 3 at 8 Hz


def test_we_weighs_a_rotational_sine():
    fs = 1000.0
    res = comfort(_sine(2.0, 1.0, 20.0, fs), fs, WE, skip=10_000)
    assert res.weighting == 'We'
    assert res.rms == pytest.approx(0.512 / math.sqrt(2.0), rel=2e-3)  # Table 4 at 2 Hz


def test_mtvv_catches_a_short_burst_that_the_rms_dilutes():
    fs = 1000.0
    x = np.zeros(40_000)
    x[30_000:30_500] = _sine(8.0, 3.0, 0.5, fs)  # half a second of vibration in 40 s
    res = comfort(x, fs, WK, skip=10_000)
    assert res.mtvv > 3.0 * res.rms
    assert res.vdv > 0.0


def test_mtvv_is_nan_below_one_second():
    res = comfort(_sine(8.0, 1.0, 1.5, 1000.0), 1000.0, WK, skip=1000)
    assert math.isnan(res.mtvv) and res.rms > 0


def test_metrics_skip_the_start_but_weigh_from_the_first_sample():
    fs = 1000.0
    x = _sine(8.0, 1.0, 12.0, fs)
    full = weigh(x, fs, WK)
    res = comfort(x, fs, WK, skip=2000)
    assert res.rms == pytest.approx(float(np.sqrt(np.mean(full[2000:] ** 2))), rel=1e-12)


def test_zero_signal_has_nan_crest():
    res = comfort(np.zeros(3000), 1000.0, WE)
    assert res.rms == 0.0 and math.isnan(res.crest)
    assert set(res.as_dict()) == {'weighting', 'rms', 'vdv', 'mtvv', 'peak', 'crest',
                                  'duration_s'}


@pytest.mark.parametrize('fs', [200.0, 100.0, float('nan')])
def test_sample_rate_must_exceed_twice_the_band_limit(fs):
    with pytest.raises(ValueError, match='sample rate'):
        digital_sos(WK, fs)


def test_bad_inputs():
    with pytest.raises(ValueError, match='1-D'):
        comfort(np.zeros((3, 3)), 1000.0, WK)
    with pytest.raises(ValueError, match='skip'):
        comfort(np.zeros(10), 1000.0, WK, skip=10)
    with pytest.raises(ValueError, match='f1_hz must be below f2_hz'):
        Weighting('x', 10.0, 1.0)
    with pytest.raises(ValueError, match='all of'):
        Weighting('x', 0.4, 100.0, f3_hz=1.0)
    with pytest.raises(ValueError, match='> 0'):
        Weighting('x', 0.4, 100.0, 1.0, 1.0, -0.63)

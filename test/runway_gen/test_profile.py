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

"""Tests of runway_gen.profile: CSV parsing, bumps, and the deterministic runway source."""

import math
from pathlib import Path
import tempfile

from gear_hil.base.errors import ParameterError
from hypothesis import example, given, strategies as st
import numpy as np
import pytest
from runway_gen import (bump_profile, Profile, ProfileError, ProfileRunway, RunwayError,
                        RunwaySource)
from runway_gen.profile import SINGLE_COLUMNS, TRACK_COLUMNS, write_profile_csv

WHEELBASE_M = 9.70


def write(tmp_path, text, name='runway.csv'):
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


# --- CSV ---------------------------------------------------------------------------------

def test_csv_with_one_elevation_column_feeds_all_tracks(tmp_path):
    path = write(tmp_path, 'distance_m,elevation_m\n0.0,0.0\n1.0,0.01\n\n2.5,-0.02\n')
    prof = Profile.from_csv(path)
    np.testing.assert_array_equal(prof.distance_m, [0.0, 1.0, 2.5])
    np.testing.assert_array_equal(prof.elevation_m, [[0.0] * 3, [0.01] * 3, [-0.02] * 3])
    assert (prof.start_m, prof.end_m) == (0.0, 2.5)


def test_csv_with_three_columns_in_any_order(tmp_path):
    path = write(tmp_path, '\ufeff right_main_m, distance_m ,nose_m,left_main_m\n'
                           '3,0,1,2\n6,10,4,5\n')
    prof = Profile.from_csv(str(path))
    np.testing.assert_array_equal(prof.distance_m, [0.0, 10.0])
    np.testing.assert_array_equal(prof.elevation_m, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])


@pytest.mark.parametrize('text, fragment', [
    ('', 'is empty'),
    ('\n\n', 'is empty'),
    ('0.0,0.0\n1.0,0.1\n2.0,0.2\n', 'line 1: no header row'),
    ('distance_m,height_m\n0,0\n1,0\n', 'line 1: columns distance_m,height_m; expected'),
    ('distance_m\n0\n1\n', 'line 1: columns distance_m; expected'),
    ('distance_m,elevation_m,nose_m\n0,0,0\n1,0,0\n', 'columns distance_m,elevation_m,nose_m'),
    ('distance_m,nose_m,left_main_m\n0,0,0\n1,0,0\n', 'expected distance_m,elevation_m or'),
    ('distance_m,elevation_m,elevation_m\n0,0,0\n1,0,0\n', 'duplicate column(s) elevation_m'),
    ('distance_m,elevation_m\n', '0 data row(s)'),
    ('distance_m,elevation_m\n0,0\n', '1 data row(s)'),
    ('distance_m,elevation_m\n0,0\n1\n', 'line 3: 1 field(s), expected 2'),
    ('distance_m,elevation_m\n0,0\n1,0,5\n', 'line 3: 3 field(s), expected 2'),
    ('distance_m,elevation_m\n0,0\n1,abc\n', "line 3 column elevation_m: not a number: 'abc'"),
    ('distance_m,elevation_m\n0,0\n1,\n', "line 3 column elevation_m: not a number: ''"),
    ('distance_m,elevation_m\n0,0\nx,1\n', "line 3 column distance_m: not a number: 'x'"),
    ('distance_m,elevation_m\n0,0\n1,nan\n', "line 3 column elevation_m: not finite: 'nan'"),
    ('distance_m,elevation_m\n0,0\ninf,0\n', "line 3 column distance_m: not finite: 'inf'"),
    ('distance_m,elevation_m\n0,0\n1,0\n1,0\n', 'line 4 column distance_m: 1.0 is not greater'),
    ('distance_m,elevation_m\n0,0\n2,0\n\n1,0\n', 'line 5 column distance_m: 1.0 is not'),
])
def test_bad_csv_raises_one_line_naming_file_and_place(tmp_path, text, fragment):
    path = write(tmp_path, text, 'bad_runway.csv')
    with pytest.raises(ProfileError) as exc_info:
        Profile.from_csv(path)
    message = str(exc_info.value)
    assert '\n' not in message
    assert str(path) in message
    assert fragment in message


def test_unreadable_files_raise_profile_error(tmp_path):
    for path in (tmp_path / 'missing.csv', tmp_path):
        with pytest.raises(ProfileError) as exc_info:
            Profile.from_csv(path)
        assert f'cannot read runway profile {path}' in str(exc_info.value)
    binary = tmp_path / 'binary.csv'
    binary.write_bytes(b'\xff\xfe\x00distance')
    with pytest.raises(ProfileError, match='not UTF-8'):
        Profile.from_csv(binary)


def test_profile_error_is_a_value_error_and_a_runway_error():
    assert issubclass(ProfileError, ValueError)
    assert issubclass(ProfileError, RunwayError)


@pytest.mark.parametrize('x, z, fragment', [
    ([0.0], [0.0], 'at least 2 points'),
    ([0.0, 1.0], np.zeros((3, 3)), 'must have shape (2, 3)'),
    ([0.0, 1.0], np.zeros((2, 2)), 'must have shape (2, 3)'),
    ([0.0, np.nan], [0.0, 0.0], 'finite'),
    ([0.0, 1.0], [0.0, np.inf], 'finite'),
    ([0.0, 2.0, 1.0], [0.0, 0.0, 0.0], 'point 2 (1.0) follows 2.0'),
    (['a', 'b'], [0.0, 0.0], 'must be numbers'),
])
def test_profile_constructor_validates(x, z, fragment):
    with pytest.raises(ProfileError) as exc_info:
        Profile(x, z)
    assert fragment in str(exc_info.value)


def test_profile_arrays_are_read_only_copies():
    x = np.array([0.0, 1.0])
    prof = Profile(x, [0.0, 1.0])
    x[0] = -5.0
    assert prof.distance_m[0] == 0.0
    assert prof.elevation_m.shape == (2, 3)
    with pytest.raises(ValueError):
        prof.elevation_m[0, 0] = 1.0


# --- bumps -------------------------------------------------------------------------------

def test_bump_shape_on_selected_tracks():
    h, length, x0 = 0.03, 2.0, 5.0
    prof = bump_profile(h, length, x0, gears=('left_main',), end_m=20.0)
    assert (prof.start_m, prof.end_m) == (0.0, 20.0)
    x = np.array([0.0, 4.9, 5.0, 5.5, 6.0, 6.5, 7.0, 7.1, 20.0])
    left = prof.elevation_at(x, 1)
    expected = np.where((x >= x0) & (x <= x0 + length),
                        0.5 * h * (1.0 - np.cos(2.0 * np.pi * (x - x0) / length)), 0.0)
    np.testing.assert_allclose(left, expected, atol=1e-15)
    assert left.max() == pytest.approx(h)
    assert np.all(prof.elevation_m[:, [0, 2]] == 0.0)
    everywhere = bump_profile(h, length, x0, end_m=20.0)
    np.testing.assert_array_equal(everywhere.distance_m, prof.distance_m)
    for gear in range(3):
        np.testing.assert_array_equal(everywhere.elevation_m[:, gear], prof.elevation_m[:, 1])


@pytest.mark.parametrize('kwargs, field', [
    ({'gears': ('tail',)}, 'gears'),
    ({'gears': ()}, 'gears'),
    ({'length_m': 0.0}, 'length_m'),
    ({'height_m': float('nan')}, 'height_m'),
    ({'start_m': float('inf')}, 'start_m'),
    ({'points': 2}, 'points'),
])
def test_bump_arguments_are_validated(kwargs, field):
    args = {'height_m': 0.02, 'length_m': 1.0, 'start_m': 0.0, **kwargs}
    with pytest.raises(ParameterError) as exc_info:
        bump_profile(**args)
    assert exc_info.value.field == field


def test_nose_meets_the_bump_at_x0_over_v_and_the_mains_wheelbase_later():
    h, length, x0, speed, dt = 0.02, 1.0, 10.0, 5.0, 0.001
    runway = ProfileRunway(bump_profile(h, length, x0, end_m=40.0), speed, dt, WHEELBASE_M)
    assert isinstance(runway, RunwaySource)
    assert runway.delay_s == pytest.approx(WHEELBASE_M / speed)
    block = runway.generate(6000)
    z, t = block.elevation_m, block.time_s
    onset_nose = t[np.flatnonzero(z[:, 0] > 0.0)[0]]
    onset_main = t[np.flatnonzero(z[:, 1] > 0.0)[0]]
    # First sample strictly past the bump start: within one step (+ rounding) after it.
    assert 0.0 < onset_nose - x0 / speed <= dt + 1e-9
    assert 0.0 < onset_main - (x0 + WHEELBASE_M) / speed <= dt + 1e-9
    assert np.array_equal(z[:, 1], z[:, 2])
    # Peaks at the bump centre, h high.
    assert abs(t[np.argmax(z[:, 0])] - (x0 + 0.5 * length) / speed) <= dt
    assert abs(t[np.argmax(z[:, 1])] - (x0 + 0.5 * length + WHEELBASE_M) / speed) <= dt
    # Whole history against the analytic bump. Linear interpolation over 128 intervals
    # errs by at most (h / 2) (2 pi / L)^2 (L / 128)^2 / 8 = h pi^2 / (4 * 128^2).
    tol = h * np.pi ** 2 / (4 * 128 ** 2) + 1e-15
    for gear, shift in ((0, 0.0), (1, WHEELBASE_M)):
        x = speed * t - shift
        on = (x >= x0) & (x <= x0 + length)
        exact = np.where(on, 0.5 * h * (1.0 - np.cos(2.0 * np.pi * (x - x0) / length)), 0.0)
        np.testing.assert_allclose(z[:, gear], exact, rtol=0.0, atol=tol)


def test_rate_is_the_forward_difference_and_follows_the_slope():
    h, length, x0, speed, dt = 0.02, 1.0, 1.0, 5.0, 0.001
    runway = ProfileRunway(bump_profile(h, length, x0, end_m=30.0), speed, dt, WHEELBASE_M)
    a, b = runway.generate(300), runway.generate(300)
    z = np.concatenate([a.elevation_m, b.elevation_m])
    rate = np.concatenate([a.rate_m_per_s, b.rate_m_per_s])
    np.testing.assert_allclose(rate[:-1], np.diff(z, axis=0) / dt, rtol=1e-12, atol=1e-12)
    # At mid-step the slope of the bump times V; peak rate pi h V / L.
    t_mid = a.time_s[:-1] + 0.5 * dt
    x = speed * t_mid
    slope = np.where((x >= x0) & (x <= x0 + length),
                     0.5 * h * 2.0 * np.pi / length * np.sin(2.0 * np.pi * (x - x0) / length), 0.0)
    np.testing.assert_allclose(a.rate_m_per_s[:-1, 0], speed * slope,
                               atol=0.01 * np.pi * h * speed / length)


def test_chunked_profile_generation_is_bit_identical():
    prof = bump_profile(0.02, 1.0, 2.0, end_m=50.0)
    whole = ProfileRunway(prof, 5.0, 0.001, WHEELBASE_M).generate(1000)
    runway = ProfileRunway(prof, 5.0, 0.001, WHEELBASE_M)
    parts = [runway.generate(k) for k in (1, 7, 992)]
    for name in ('elevation_m', 'rate_m_per_s'):
        assert np.array_equal(np.concatenate([getattr(p, name) for p in parts]),
                              getattr(whole, name))


def test_tracks_hold_the_first_value_before_the_profile_start():
    prof = Profile([0.0, 100.0], np.array([[0.01, 0.02, 0.03], [0.01, 0.02, 0.03]]))
    block = ProfileRunway(prof, 10.0, 0.1, WHEELBASE_M).generate(5)
    np.testing.assert_array_equal(block.elevation_m, np.tile([0.01, 0.02, 0.03], (5, 1)))
    assert np.all(block.rate_m_per_s == 0.0)


def test_too_short_profile_raises_and_leaves_the_state_unchanged():
    speed, dt, n = 5.0, 0.01, 400
    runway = ProfileRunway(Profile([0.0, 1.0], [0.0, 0.0]), speed, dt, WHEELBASE_M)
    end = runway.required_length_m(n * dt)
    assert end == pytest.approx(20.0)
    runway = ProfileRunway(bump_profile(0.01, 1.0, 5.0, end_m=end), speed, dt, WHEELBASE_M)
    runway.generate(n - 100)
    with pytest.raises(ProfileError) as exc_info:
        runway.generate(101)
    message = str(exc_info.value)
    assert '\n' not in message
    assert 'too short' in message and 'ends at 20 m' in message
    assert runway.steps_generated == n - 100
    assert runway.generate(100).n_steps == 100  # exactly enough
    with pytest.raises(ProfileError):
        runway.generate(1)


def test_runway_reads_a_csv_profile(tmp_path):
    path = write(tmp_path, 'distance_m,elevation_m\n0,0\n10,0.1\n100,0.1\n')
    runway = ProfileRunway(Profile.from_csv(path), 10.0, 0.1, WHEELBASE_M)
    block = runway.generate(10)
    np.testing.assert_allclose(block.elevation_m[:, 0], 0.01 * np.arange(10) * 1.0,
                               atol=1e-15)
    assert math.isclose(block.rate_m_per_s[3, 0], 0.1)


@pytest.mark.parametrize('kwargs, field', [
    ({'speed_m_per_s': 0.0}, 'speed_m_per_s'),
    ({'dt_s': -0.1}, 'dt_s'),
    ({'wheelbase_m': float('nan')}, 'wheelbase_m'),
    ({'profile': 'runway.csv'}, 'profile'),
])
def test_runway_arguments_are_validated(kwargs, field):
    args = {'profile': bump_profile(0.01, 1.0, 0.0), 'speed_m_per_s': 5.0, 'dt_s': 0.01,
            'wheelbase_m': WHEELBASE_M, **kwargs}
    with pytest.raises(ParameterError) as exc_info:
        ProfileRunway(**args)
    assert exc_info.value.field == field


def test_write_profile_csv_round_trips_exactly_and_never_overwrites(tmp_path):
    from runway_gen import write_profile_csv

    profile = bump_profile(0.0123456789, 0.3, 1.0 / 3.0, gears=('left_main',), end_m=7.0)
    path = write_profile_csv(profile, tmp_path / 'p.csv')
    back = Profile.from_csv(path)
    np.testing.assert_array_equal(back.distance_m, profile.distance_m)
    np.testing.assert_array_equal(back.elevation_m, profile.elevation_m)
    before = path.read_bytes()
    with pytest.raises(ProfileError, match='exists'):
        write_profile_csv(profile, path)
    assert path.read_bytes() == before


def test_check_covers_accepts_a_profile_ending_exactly_at_the_run_and_no_shorter():
    n, speed, dt = 1400, 18.0, 0.001  # speed * n * dt = 25.200000000000003, not 25.2
    exact = ProfileRunway(Profile([0.0, 25.2], [0.0, 0.0]), speed, dt, 12.0)
    exact.check_covers(n)
    assert exact.generate(n).n_steps == n
    short = ProfileRunway(Profile([0.0, 25.19], [0.0, 0.0]), speed, dt, 12.0)
    with pytest.raises(ProfileError, match='too short: it ends at 25.19 m'):
        short.check_covers(n)
    assert short.steps_generated == 0


# --- Property-based: the CSV parser never fails but with a ProfileError (issue 5 item 6) --

_FIELD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10 ** 30, 10 ** 30).map(str),
    st.sampled_from(['', ' ', 'nan', '-inf', '1e999', '0x10', '1_0', '"', '""', 'abc', '\x00',
                     *SINGLE_COLUMNS, *TRACK_COLUMNS]),
    st.text(max_size=8))


@st.composite
def _csv_like(draw):
    """CSV-shaped text: a header that is often right, rows of numbers-or-junk."""
    header = draw(st.one_of(st.sampled_from([','.join(SINGLE_COLUMNS), ','.join(TRACK_COLUMNS),
                                             'distance_m,nose_m', 'elevation_m,distance_m']),
                            st.lists(_FIELD, max_size=5).map(','.join)))
    width = draw(st.integers(1, 5))
    rows = draw(st.lists(st.lists(_FIELD, min_size=width, max_size=width).map(','.join),
                         max_size=6))
    sep = draw(st.sampled_from(['\n', '\r\n', '\r']))
    return sep.join([header, *rows]) + draw(st.sampled_from(['', sep]))


def _from_bytes(data: bytes):
    """Write ``data`` to a fresh file and parse it."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / 'profile.csv'
        path.write_bytes(data)
        return Profile.from_csv(path)


@given(st.one_of(_csv_like().map(lambda t: t.encode('utf-8')), st.binary(max_size=300),
                 st.text(max_size=300).map(lambda t: t.encode('utf-8', 'surrogatepass'))))
@example(b'distance_m,elevation_m\n0,0\n1,0\x00\n')
@example(b'\xef\xbb\xbfdistance_m,elevation_m\n0,0\n1,1\n')
@example(b'distance_m,elevation_m\n0,1e308\n1,-1e308\n')
def test_any_file_parses_or_raises_a_profile_error(data):
    try:
        prof = _from_bytes(data)
    except ProfileError as exc:
        assert isinstance(exc, RunwayError) and '\n' not in str(exc)
        return
    # What parses is a valid profile: >= 2 finite, strictly increasing points.
    assert prof.distance_m.shape[0] >= 2 and np.all(np.diff(prof.distance_m) > 0.0)
    assert np.all(np.isfinite(prof.elevation_m)) and prof.elevation_m.shape[1] == 3


_FINITE = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, allow_subnormal=True)


@st.composite
def _profiles(draw):
    """Draw a valid profile: strictly increasing distances, any finite elevations."""
    n = draw(st.integers(2, 30))
    start = draw(_FINITE)
    steps = draw(st.lists(st.floats(1e-6, 1e3), min_size=n - 1, max_size=n - 1))
    x = np.concatenate([[start], start + np.cumsum(steps)])
    if not np.all(np.diff(x) > 0.0):  # rounding of a large start can merge points
        x = np.unique(x)
    z = np.array(draw(st.lists(st.tuples(_FINITE, _FINITE, _FINITE), min_size=x.size,
                               max_size=x.size)))
    return Profile(x, z) if x.size >= 2 else Profile([0.0, 1.0], np.zeros((2, 3)))


@given(_profiles())
def test_written_profiles_read_back_exactly(prof):
    with tempfile.TemporaryDirectory() as folder:
        path = write_profile_csv(prof, Path(folder) / 'p.csv')
        back = Profile.from_csv(path)
        with pytest.raises(ProfileError, match='never overwritten'):
            write_profile_csv(prof, path)
    np.testing.assert_array_equal(back.distance_m, prof.distance_m)
    np.testing.assert_array_equal(back.elevation_m, prof.elevation_m)


@given(st.lists(st.one_of(_FINITE, st.just(math.nan), st.just(math.inf), st.text(max_size=3),
                          st.none()), max_size=6),
       st.lists(st.lists(st.one_of(_FINITE, st.just(math.nan), st.none()), max_size=4),
                max_size=6))
def test_the_constructor_takes_arrays_or_raises_a_profile_error(x, z):
    try:
        prof = Profile(x, z)
    except ProfileError:
        return
    assert np.all(np.diff(prof.distance_m) > 0.0) and np.all(np.isfinite(prof.elevation_m))

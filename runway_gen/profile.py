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

"""Deterministic runway profiles: CSV files and 1 - cos bumps, read like the random runway.

Runway coordinate: distance x along the runway, m. At time t the nose tyre is at
x = V t and both main tyres at x = V t - (a + b), so the mains meet every feature
(a + b) / V after the nose. Between profile points the elevation is interpolated
linearly; before the first point a track holds its first value (the mains start
(a + b) behind the nose, usually before the profile start). Running the nose past the
last point is an error (:class:`ProfileError`): size the profile with
:meth:`ProfileRunway.required_length_m`.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Sequence, TextIO

from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
import numpy as np
from numpy.typing import ArrayLike, NDArray
from runway_gen.base import check_n_steps, check_positive, RunwayBlock
from runway_gen.errors import ProfileError

SINGLE_COLUMNS = ('distance_m', 'elevation_m')
TRACK_COLUMNS = ('distance_m', 'nose_m', 'left_main_m', 'right_main_m')

# Relative slack on the end-of-profile check, for V * n * dt rounding.
_END_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class Profile:
    """Runway elevation of the three tracks against distance.

    Attributes
    ----------
    distance_m : numpy.ndarray
        Distance along the runway, m, shape (n,), finite and strictly increasing, n >= 2.
    elevation_m : numpy.ndarray
        Elevation, m, shape (n, 3) in [nose, left_main, right_main] order; a shape (n,)
        input is used for all three tracks.

    Both arrays are stored as read-only float copies.

    """

    distance_m: NDArray[np.float64]
    elevation_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        """Check shapes and values; store read-only float copies."""
        try:
            x = np.array(self.distance_m, dtype=float)
            z = np.array(self.elevation_m, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ProfileError(f'runway profile values must be numbers: {exc}') from None
        if x.ndim != 1 or x.shape[0] < 2:
            raise ProfileError(f'runway profile needs at least 2 points in a 1-D distance_m, '
                               f'got shape {x.shape}')
        if z.ndim == 1:
            z = np.repeat(z[:, np.newaxis], 3, axis=1)
        if z.shape != (x.shape[0], 3):
            raise ProfileError(f'runway profile elevation_m must have shape ({x.shape[0]}, 3) '
                               f'or ({x.shape[0]},), got {z.shape}')
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise ProfileError('runway profile values must be finite')
        bad = np.flatnonzero(np.diff(x) <= 0.0)
        if bad.size:
            i = int(bad[0])
            raise ProfileError(f'runway profile distance_m must be strictly increasing: '
                               f'point {i + 1} ({float(x[i + 1])!r}) follows {float(x[i])!r}')
        x.setflags(write=False)
        z.setflags(write=False)
        object.__setattr__(self, 'distance_m', x)
        object.__setattr__(self, 'elevation_m', z)

    @property
    def start_m(self) -> float:
        """First distance, m."""
        return float(self.distance_m[0])

    @property
    def end_m(self) -> float:
        """Last distance, m."""
        return float(self.distance_m[-1])

    def elevation_at(self, x_m: ArrayLike, gear: int) -> NDArray[np.float64]:
        """Interpolate one track (0 nose, 1 left_main, 2 right_main), holding the end values."""
        return np.interp(x_m, self.distance_m, self.elevation_m[:, gear])

    @classmethod
    def from_csv(cls, path: str | Path) -> Profile:
        """Read a profile from a CSV file with a header row.

        Columns (any order): ``distance_m`` and either ``elevation_m`` (used for all three
        tracks) or ``nose_m, left_main_m, right_main_m``. Blank lines are skipped.

        Raises
        ------
        ProfileError
            One line naming the file and the line / column at fault.

        """
        try:
            with open(path, newline='', encoding='utf-8-sig') as stream:
                rows = _numbered_rows(stream)
        except OSError as exc:
            raise ProfileError(f'cannot read runway profile {path}: '
                               f'{exc.strerror or exc}') from None
        except UnicodeDecodeError:
            raise ProfileError(f'cannot read runway profile {path}: not UTF-8 text') from None
        except csv.Error as exc:
            raise ProfileError(f'runway profile {path}: malformed CSV: {exc}') from None
        if not rows:
            raise ProfileError(f'runway profile {path} is empty (expected a header row)')
        header_line, header = rows[0]
        names = [h.strip() for h in header]
        columns = _column_layout(path, header_line, names)
        data = rows[1:]
        if len(data) < 2:
            raise ProfileError(f'runway profile {path} has {len(data)} data row(s); '
                               f'at least 2 are needed')
        values = np.empty((len(data), len(names)))
        for r, (line, row) in enumerate(data):
            if len(row) != len(names):
                raise ProfileError(f'runway profile {path} line {line}: {len(row)} field(s), '
                                   f'expected {len(names)} ({_shown(names)})')
            for c, text in enumerate(row):
                values[r, c] = _parse_value(path, line, names[c], text)
        x = values[:, names.index('distance_m')]
        for r in range(1, len(data)):
            if not x[r] > x[r - 1]:
                raise ProfileError(f'runway profile {path} line {data[r][0]} column '
                                   f'distance_m: {float(x[r])!r} is not greater than the '
                                   f'previous {float(x[r - 1])!r} (distance must be '
                                   f'strictly increasing)')
        z = np.stack([values[:, names.index(c)] for c in columns], axis=1)
        return cls(x, z)


def write_profile_csv(profile: Profile, path: str | Path) -> Path:
    """Write ``profile`` as CSV (distance_m, nose_m, left_main_m, right_main_m), exactly.

    Values are written with ``repr``, so :meth:`Profile.from_csv` reads back the same
    floats. An existing file is never overwritten (:class:`ProfileError`).
    """
    path = Path(path)
    try:
        with open(path, 'x', newline='', encoding='utf-8') as stream:
            writer = csv.writer(stream)
            writer.writerow(['distance_m', *(f'{g}_m' for g in GEARS)])
            for x, z in zip(profile.distance_m.tolist(), profile.elevation_m.tolist()):
                writer.writerow([repr(x), *(repr(v) for v in z)])
    except FileExistsError:
        raise ProfileError(f'{path} exists; a profile file is never overwritten') from None
    except OSError as exc:
        raise ProfileError(f'cannot write runway profile {path}: {exc.strerror or exc}') from None
    return path


def _numbered_rows(stream: TextIO) -> list[tuple[int, list[str]]]:
    """Return (line number, fields) for every non-blank CSV row."""
    reader = csv.reader(stream)
    out = []
    for row in reader:
        if not row or all(not f.strip() for f in row):
            continue
        out.append((reader.line_num, row))
    return out


def _column_layout(path: str | Path, line: int, names: list[str]) -> list[str]:
    """Check the header; return the elevation columns in gear order."""
    if any(_is_number(n) for n in names):
        raise ProfileError(f'runway profile {path} line {line}: no header row '
                           f'(expected distance_m,elevation_m or '
                           f'{",".join(TRACK_COLUMNS)})')
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ProfileError(f'runway profile {path} line {line}: duplicate column(s) '
                           f'{_shown(dup)}')
    if set(names) == set(SINGLE_COLUMNS):
        return ['elevation_m'] * 3
    if set(names) == set(TRACK_COLUMNS):
        return list(TRACK_COLUMNS[1:])
    raise ProfileError(f'runway profile {path} line {line}: columns {_shown(names)}; '
                       f'expected distance_m,elevation_m or {",".join(TRACK_COLUMNS)}')


def _shown(names: list[str]) -> str:
    """Join column names for a one-line message (a quoted name may hold a line break)."""
    return ','.join(n.replace('\r', '\\r').replace('\n', '\\n') for n in names)


def _is_number(text: str) -> bool:
    """Tell whether ``text`` parses as a float."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def _parse_value(path: str | Path, line: int, column: str, text: str) -> float:
    """Parse one CSV field as a finite float, or raise ProfileError naming its place."""
    try:
        value = float(text)
    except ValueError:
        raise ProfileError(f'runway profile {path} line {line} column {column}: '
                           f'not a number: {text.strip()!r}') from None
    if not math.isfinite(value):
        raise ProfileError(f'runway profile {path} line {line} column {column}: '
                           f'not finite: {text.strip()!r}')
    return value


def bump_profile(height_m: float, length_m: float, start_m: float,
                 gears: Sequence[str] = GEARS, *, end_m: float | None = None,
                 points: int = 129) -> Profile:
    """Return a 1 - cos bump z = h/2 (1 - cos(2 pi (x - x0) / L)) on [x0, x0 + L], 0 elsewhere.

    Parameters
    ----------
    height_m : float
        Bump height h, m (negative for a dip).
    length_m : float
        Bump length L, m, > 0.
    start_m : float
        Bump start x0, m.
    gears : sequence of str
        Tracks carrying the bump, among ``'nose', 'left_main', 'right_main'``; the others
        stay flat.
    end_m : float, optional
        Last profile distance, m (default x0 + L). Extend it to run past the bump.
    points : int
        Profile points over the bump (>= 3); linear interpolation between them.

    Returns
    -------
    Profile
        Distances from min(0, x0) to max(end_m, x0 + L).

    """
    if not math.isfinite(height_m):
        raise ParameterError('height_m', f'must be finite, got {height_m!r}')
    length_m = check_positive('length_m', length_m)
    if not math.isfinite(start_m):
        raise ParameterError('start_m', f'must be finite, got {start_m!r}')
    if isinstance(gears, str):
        gears = (gears,)
    unknown = [g for g in gears if g not in GEARS]
    if unknown or not gears:
        raise ParameterError('gears', f'must be a non-empty subset of {", ".join(GEARS)}, '
                             f'got {tuple(gears)!r}')
    if isinstance(points, bool) or not isinstance(points, int) or points < 3:
        raise ParameterError('points', f'must be an integer >= 3, got {points!r}')
    stop = start_m + length_m
    last = stop if end_m is None else max(float(end_m), stop)
    x_bump = start_m + length_m * np.linspace(0.0, 1.0, points)
    head = [min(0.0, start_m)] if min(0.0, start_m) < start_m else []
    tail = [last] if last > stop else []
    x = np.concatenate([head, x_bump, tail])
    shape = np.zeros_like(x)
    on = (x >= start_m) & (x <= stop)
    shape[on] = 0.5 * height_m * (1.0 - np.cos(2.0 * np.pi * (x[on] - start_m) / length_m))
    z = np.zeros((x.size, 3))
    for g in gears:
        z[:, GEARS.index(g)] = shape
    return Profile(x, z)


class ProfileRunway:
    """Deterministic runway source over a :class:`Profile`, same interface as the generator.

    Parameters
    ----------
    profile : Profile
        The runway.
    speed_m_per_s : float
        Taxi speed V, m/s; the nose is at x = V t.
    dt_s : float
        Sample time, s.
    wheelbase_m : float
        a + b, m; the mains are at x = V t - (a + b).

    Notes
    -----
    Elevation z[k] at t_k = k dt and rate (z[k+1] - z[k]) / dt, the same forward-difference
    convention as :class:`~runway_gen.generator.RunwayGenerator`. Before the profile start a
    track holds its first value; ``generate`` raises :class:`ProfileError` if the nose would
    pass the profile end (the lookahead sample included).

    """

    def __init__(self, profile: Profile, speed_m_per_s: float, dt_s: float,
                 wheelbase_m: float):
        if not isinstance(profile, Profile):
            raise ParameterError('profile', f'expected Profile, got {type(profile).__name__}')
        self._profile = profile
        self._speed = check_positive('speed_m_per_s', speed_m_per_s)
        self._dt_s = check_positive('dt_s', dt_s)
        self._wheelbase_m = check_positive('wheelbase_m', wheelbase_m)
        self._k = 0

    @property
    def profile(self) -> Profile:
        """The profile."""
        return self._profile

    @property
    def dt_s(self) -> float:
        """Sample time, s."""
        return self._dt_s

    @property
    def speed_m_per_s(self) -> float:
        """Taxi speed, m/s."""
        return self._speed

    @property
    def delay_s(self) -> float:
        """Nose-to-main delay (a + b) / V, s (exact: the profile is interpolated)."""
        return self._wheelbase_m / self._speed

    @property
    def steps_generated(self) -> int:
        """Number of steps already returned (the start step of the next block)."""
        return self._k

    def required_length_m(self, duration_s: float) -> float:
        """Profile end distance needed to run ``duration_s`` from t = 0: V * duration, m.

        ``generate`` over n steps needs ``required_length_m(n * dt_s)`` (the last rate uses
        the sample at t = n dt).
        """
        return self._speed * float(duration_s)

    def check_covers(self, n_steps: int) -> None:
        """Raise :class:`ProfileError` unless the next ``n_steps`` samples are on the profile.

        The same test as :meth:`generate` applies, so a run checked here cannot fail later.
        """
        n = check_n_steps(n_steps)
        reach = self._speed * ((self._k + n) * self._dt_s)
        end = self._profile.end_m
        if reach > end + _END_TOLERANCE * max(1.0, abs(end)):
            raise ProfileError(f'runway profile too short: it ends at {end:.12g} m but the '
                               f'nose reaches {reach:.12g} m at t = '
                               f'{(self._k + n) * self._dt_s:g} s (steps {self._k} to '
                               f'{self._k + n - 1} requested); it must extend to at least '
                               f'{reach:.12g} m')

    def generate(self, n_steps: int) -> RunwayBlock:
        """Return the next ``n_steps`` samples; the state is unchanged on error."""
        n = check_n_steps(n_steps)
        self.check_covers(n)
        steps = self._k + np.arange(n + 1)
        x_nose = self._speed * (steps * self._dt_s)
        x = np.stack([x_nose, x_nose - self._wheelbase_m, x_nose - self._wheelbase_m], axis=1)
        z = np.stack([self._profile.elevation_at(x[:, i], i) for i in range(3)], axis=1)
        block = RunwayBlock(np.ascontiguousarray(z[:-1]), (z[1:] - z[:-1]) / self._dt_s,
                            self._k, self._dt_s)
        self._k += n
        return block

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

"""Recorded runs as named signals, their statistics and ISO 2631-1 ride metrics (pure).

Loading. :func:`load` reads an ``.mcap`` file or a rosbag2 directory (``metadata.yaml``
naming one or more MCAP files, storage ``mcap``) with :func:`gear_hil.bag.columnar.read_columns`:
each topic's messages decoded at once into numpy columns (see that module for how, and how
it falls back to mcap_ros2), ordered by ``header.stamp`` (ties keep file order). The result
is a :class:`Run`: named :class:`Signal` objects (:data:`SIGNALS`), the topics' arrays, and
the recording's metadata; ``config`` is the run configuration the recorder (or ``simulate
--out``) stored as metadata ``gear_hil`` / ``config``.

Statistics (:func:`analyze`), over the samples stamped at or after the settling time
(``settle_s``; default the run's own ``settle_s`` from its metadata, else 5 s):

- RMS (about zero, i.e. about static equilibrium, as ``gear-hil simulate`` reports it),
  peak max |x| and crest factor peak/RMS;
- PSD by ``scipy.signal.welch``: one-sided density, Hann window, segments of
  ``psd_segment_s`` = 8.192 s (8192 samples at 1 kHz, a power of two for the FFT;
  resolution 0.122 Hz, enough for the 1-2 Hz airframe modes), 50 % overlap, the mean of
  the whole analysed window removed from each segment (scipy's default removes each
  segment's own mean: slower, and it only moves the lowest bins of a stationary
  response); shorter signals use one segment of their whole length. Its integral is the
  variance; ``psd_peak_hz`` is the frequency of its maximum above 0 Hz.
- ISO 2631-1 on the fuselage accelerations (:mod:`gear_hil.analysis.iso2631`): Wk on bounce
  (m/s^2), We on pitch and roll (rad/s^2); weighted RMS, VDV and MTVV. Needs uniform
  samples above 200 Hz; otherwise ``comfort`` is empty and ``comfort_note`` says why.

Controller state (contract v1.2). Each term of ``/gear/<gear>/controller_state`` is the
signal ``controller_state.<gear>.<term>`` (its unit from the SI suffix of the term's name,
:func:`term_unit`); :func:`analyze` adds per gear the RMS of every term over its finite
samples (and, for a term with NaN samples, the share left out: a law's terms are NaN
while the safety layer decides), and the share of samples ``saturated`` and at the
``safe_position`` (``Analysis.controller``).

``force.<gear>`` is the strut effort re-labelled to the step it acts from: the strut sample
at t_k carries Q_{k-1} (docs/interfaces.md), so ``force`` holds Q_k at t_k for k = 0..n-2.
Its RMS (``active_force``) therefore misses the last step's force, which no message carries;
over n - settle steps that is one sample fewer than ``gear-hil simulate`` uses.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import math
from pathlib import Path
from types import MappingProxyType
from typing import Callable, Iterable, Mapping

from gear_hil.analysis import iso2631
from gear_hil.bag.columnar import ColumnarRun, read_columns, TopicColumns
from gear_hil.bag.rosbag2 import recording_files
from gear_hil.base.errors import RecordingError, RecordingFormatError
from gear_hil.contract import topics as names
import numpy as np
from scipy import signal as sps

__all__ = ['DEFAULT_SETTLE_S', 'RESPONSES', 'SIGNALS', 'Analysis', 'Run', 'RunNotFoundError',
           'Signal', 'Stats', 'TopicArrays', 'analyze', 'controller_signal', 'load',
           'load_run', 'rms_table', 'statistics', 'term_unit']

DEFAULT_SETTLE_S = 5.0
PSD_SEGMENT_S = 8.192
GEARS = names.GEARS


class RunNotFoundError(RecordingError, FileNotFoundError):
    """The recording path does not exist."""


# --------------------------------------------------------------------------- loading

@dataclass(frozen=True)
class TopicArrays:
    """One topic's messages as columns: stamps (ns) and named fields (n, ...)."""

    stamp_ns: np.ndarray
    fields: dict[str, np.ndarray]

    def __getitem__(self, field: str) -> np.ndarray:
        return self.fields[field]


def _arrays(cols: TopicColumns) -> TopicArrays:
    """Return the contract's view of a topic: JointState fields, or an accel's axes."""
    if cols.type_name == 'geometry_msgs/msg/AccelStamped':
        fields = {}
        if 'linear' in cols.fields:
            fields['bounce'] = cols['linear'][:, 2]
        if 'angular' in cols.fields:
            fields.update(pitch=cols['angular'][:, 1], roll=cols['angular'][:, 0])
    else:
        fields = dict(cols.fields)
    stamp = cols.stamp_ns
    if np.any(stamp[1:] < stamp[:-1]):
        order = np.argsort(stamp, kind='stable')
        stamp, fields = stamp[order], {k: v[order] for k, v in fields.items()}
    return TopicArrays(stamp, fields)


def _read(path: str | Path, topics: Iterable[str] | None,
          progress: Callable[[int, int], None] | None = None,
          fields: Mapping[str, Iterable[str]] | None = None
          ) -> tuple[list[ColumnarRun], Path]:
    path = Path(path)
    if not path.exists():
        raise RunNotFoundError(f'{path}: no such file or directory')
    files = recording_files(path)
    sizes = [f.stat().st_size for f in files]
    runs = []
    for i, f in enumerate(files):
        done = sum(sizes[:i])
        report = None if progress is None else (
            lambda n, _, done=done: progress(done + n, sum(sizes)))
        runs.append(read_columns(f, topics, fields=fields, log_times=False, progress=report))
    return runs, path


def _merge(parts: list[TopicColumns]) -> TopicColumns:
    if len(parts) == 1:
        return parts[0]
    fields = {}
    for f in parts[0].fields:
        widths = {p[f].shape[1] for p in parts if f in p.fields}
        if len(widths) > 1 or any(f not in p.fields for p in parts):
            raise RecordingFormatError(f'{parts[0].topic}: {f} differs between the bag files')
        fields[f] = np.concatenate([p[f] for p in parts])
    names_ = {p.names for p in parts}
    decoders = {k: sum(p.decoders.get(k, 0) for p in parts) for k in ('columnar', 'library')}
    logs = [p.log_time_ns for p in parts]
    return TopicColumns(parts[0].topic, parts[0].type_name,
                        None if any(x is None for x in logs) else np.concatenate(logs),
                        np.concatenate([p.stamp_ns for p in parts]), MappingProxyType(fields),
                        names_.pop() if len(names_) == 1 else None, MappingProxyType(decoders))


def _merged(runs, wanted: Iterable[str]) -> dict[str, TopicColumns]:
    """Return each wanted topic's columns over every file of a run, in file order."""
    out = {}
    for topic in wanted:
        parts = [r.topics[topic] for r in runs if topic in r.topics]
        if parts:
            out[topic] = _merge(parts)
    return out


def load_run(path: str | Path, topics=None) -> dict[str, TopicArrays]:
    """Decode the contract topics of a recording into arrays, ordered by stamp.

    ``path`` is an MCAP file or a rosbag2 directory; ``topics`` (default every step topic,
    the IMU and the controller state topics) absent from the recording are skipped.
    """
    wanted = list(topics or names.step_topics(imu=True, state=True))
    runs, _ = _read(path, wanted)
    return {topic: _arrays(cols) for topic, cols in _merged(runs, wanted).items()}


@dataclass(frozen=True, eq=False)
class Signal:
    """One named signal: stamps (int64 ns, simulation time) and values, one per stamp."""

    name: str
    unit: str
    stamp_ns: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        stamp, values = np.asarray(self.stamp_ns), np.asarray(self.values)
        if stamp.ndim != 1 or values.ndim != 1 or stamp.shape != values.shape:
            raise ValueError(f'{self.name}: stamps {stamp.shape} and values {values.shape} '
                             'must be 1-D of one length')
        if stamp.dtype != np.int64:
            raise ValueError(f'{self.name}: stamps must be int64 ns, got {stamp.dtype}')

    def __len__(self) -> int:
        """Return the number of samples."""
        return len(self.values)

    @property
    def time_s(self) -> np.ndarray:
        """Sample times, s."""
        return self.stamp_ns * 1e-9

    def after(self, settle_s: float) -> Signal:
        """Return the samples stamped at or after ``settle_s`` (views if stamps are sorted)."""
        t0 = int(round(settle_s * 1e9))
        stamp = self.stamp_ns
        if len(stamp) < 2 or np.all(stamp[1:] >= stamp[:-1]):
            i = int(np.searchsorted(stamp, t0, 'left'))
            return Signal(self.name, self.unit, stamp[i:], self.values[i:])
        keep = stamp >= t0
        return Signal(self.name, self.unit, stamp[keep], self.values[keep])


def _gear_signals() -> dict[str, tuple[str, str, int | str, str]]:
    out = {}
    for i, g in enumerate(GEARS):
        strut = names.strut_topic(g)
        out.update({
            f'strut_travel.{g}': (strut, 'position', 0, 'm'),
            f'strut_rate.{g}': (strut, 'velocity', 0, 'm/s'),
            f'force.{g}': (strut, 'effort', 0, 'N'),
            f'valve_cmd.{g}': (names.valve_topic(g), 'position', 0, 'm'),
            f'runway.{g}': (names.RUNWAY, 'position', g, 'm'),
            f'runway_rate.{g}': (names.RUNWAY, 'velocity', g, 'm/s'),
            f'unsprung_disp.{g}': (names.AIRFRAME_STATE, 'position', f'{g}_unsprung', 'm'),
            f'unsprung_vel.{g}': (names.AIRFRAME_STATE, 'velocity', f'{g}_unsprung', 'm/s'),
            # The airframe IMU (contract v1.1), gravity removed: z - g of the specific force.
            f'attachment_accel.{g}': (names.imu_topic(g), 'linear_acceleration', 2, 'm/s^2'),
        })
    return out


#: signal name -> (topic, field, column index or joint name, unit).
SIGNALS: dict[str, tuple[str, str, int | str, str]] = {
    'bounce_accel': (names.AIRFRAME_ACCEL, 'linear', 2, 'm/s^2'),
    'pitch_accel': (names.AIRFRAME_ACCEL, 'angular', 1, 'rad/s^2'),
    'roll_accel': (names.AIRFRAME_ACCEL, 'angular', 0, 'rad/s^2'),
    'bounce_disp': (names.AIRFRAME_STATE, 'position', 'bounce', 'm'),
    'pitch_disp': (names.AIRFRAME_STATE, 'position', 'pitch', 'rad'),
    'roll_disp': (names.AIRFRAME_STATE, 'position', 'roll', 'rad'),
    'bounce_vel': (names.AIRFRAME_STATE, 'velocity', 'bounce', 'm/s'),
    'pitch_vel': (names.AIRFRAME_STATE, 'velocity', 'pitch', 'rad/s'),
    'roll_vel': (names.AIRFRAME_STATE, 'velocity', 'roll', 'rad/s'),
    **_gear_signals(),
}
#: The contract's joint order, used when a topic's names vary between messages.
_JOINTS = {names.AIRFRAME_STATE: ('bounce', 'pitch', 'roll', *[f'{g}_unsprung' for g in GEARS]),
           names.RUNWAY: GEARS, **{names.strut_topic(g): (g,) for g in GEARS},
           **{names.valve_topic(g): (g,) for g in GEARS}}
#: The statistics table: JSON key (as ``gear-hil simulate --json``, dotted) -> signal.
RESPONSES = {'bounce_accel': 'bounce_accel', 'pitch_accel': 'pitch_accel',
             'roll_accel': 'roll_accel', 'bounce_disp': 'bounce_disp',
             'pitch_disp': 'pitch_disp', 'roll_disp': 'roll_disp',
             **{f'strut_travel.{g}': f'strut_travel.{g}' for g in GEARS},
             **{f'active_force.{g}': f'force.{g}' for g in GEARS}}


#: Units of a controller state term by the suffix of its name (longest first); else '1'.
_TERM_UNITS = (('_m_per_s2', 'm/s^2'), ('_m_per_s', 'm/s'), ('_n_s_per_m', 'N s/m'),
               ('_n_per_m', 'N/m'), ('_rad_per_s', 'rad/s'), ('_rad', 'rad'), ('_m', 'm'),
               ('_n', 'N'), ('_s', 's'), ('_a', 'A'))


def term_unit(term: str) -> str:
    """Return the unit of a controller state term by its name's SI suffix ('1' if none)."""
    for suffix, unit in _TERM_UNITS:
        if term.endswith(suffix):
            return unit
    return '1'


def controller_signal(gear: str, term: str) -> str:
    """Return the signal name of a controller state term: ``controller_state.<gear>.<term>``."""
    return f'controller_state.{gear}.{term}'


def _controller_signals(topic: str, gear: str, cols: TopicColumns) -> dict[str, Signal]:
    """Return the signals of one gear's controller state (its terms, by the recorded names)."""
    if cols.names is None or 'position' not in cols.fields:
        return {}
    data, stamp = cols['position'], cols.stamp_ns
    if np.any(stamp[1:] < stamp[:-1]):
        order = np.argsort(stamp, kind='stable')
        stamp, data = stamp[order], data[order]
    out = {}
    for j, term in enumerate(cols.names[:data.shape[1]]):
        name = controller_signal(gear, term)
        out[name] = Signal(name, term_unit(term), stamp, data[:, j])
    return out


def _signal(name: str, cols: TopicColumns) -> Signal | None:
    topic, field, column, unit = SIGNALS[name]
    if field not in cols.fields:
        return None
    data = cols[field]
    if isinstance(column, str):
        joints = cols.names if cols.names is not None else _JOINTS.get(topic, ())
        if column not in joints:
            return None
        column = joints.index(column)
    if column >= data.shape[1]:
        return None
    stamp, values = cols.stamp_ns, data[:, column]
    if np.any(stamp[1:] < stamp[:-1]):
        order = np.argsort(stamp, kind='stable')
        stamp, values = stamp[order], values[order]
    if name.startswith('force.'):  # effort at t_k is the force applied from t_{k-1}
        stamp, values = stamp[:-1], values[1:]
    if name.startswith('attachment_accel.'):
        values = names.imu_accel(values)
    return Signal(name, unit, stamp, values)


@dataclass(frozen=True, eq=False)
class Run:
    """A recording loaded by :func:`load`.

    Attributes
    ----------
    path : Path
        The MCAP file or rosbag2 directory.
    signals : mapping of str to Signal
        The named signals (:data:`SIGNALS`) whose topics were loaded.
    topics : mapping of str to TopicArrays
        The loaded topics' arrays, ordered by stamp.
    metadata : mapping of str to mapping of str to str
        MCAP metadata records by name.
    config : mapping or None
        The run configuration from metadata ``gear_hil`` / ``config`` (JSON), if any.
    finished : bool
        Whether every file has its footer (False: a recorder was killed).
    decoders : mapping of str to mapping of str to int
        Per topic, messages decoded by the columnar path and by the library.

    """

    path: Path
    signals: Mapping[str, Signal]
    topics: Mapping[str, TopicArrays]
    metadata: Mapping[str, Mapping[str, str]]
    config: Mapping | None
    finished: bool
    decoders: Mapping[str, Mapping[str, int]]

    def __getitem__(self, name: str) -> Signal:
        """Return one named signal."""
        return self.signals[name]

    @property
    def settle_s(self) -> float:
        """The run's own settling time (metadata config ``settle_s``), else 5 s."""
        value = (self.config or {}).get('settle_s')
        return float(value) if isinstance(value, (int, float)) else DEFAULT_SETTLE_S


def load(path: str | Path, topics: Iterable[str] | None = None, *,
         signals: Iterable[str] | None = None, controller_state: bool = False,
         progress: Callable[[int, int], None] | None = None) -> Run:
    """Load a recording (MCAP file or rosbag2 directory) as named signals.

    Parameters
    ----------
    path : str or Path
    topics : iterable of str, optional
        Decode only these topics (default every contract step topic, the IMU and the
        controller state topics, or those of ``signals``).
    signals : iterable of str, optional
        Only these signals of :data:`SIGNALS` are needed: only their topics' fields are
        kept (less memory and time; the statistics table needs ``RESPONSES.values()``).
    controller_state : bool, optional
        With ``signals``: the controller state topics too (their ``controller_state.*``
        signals, for :attr:`Analysis.controller`).
    progress : callable, optional
        Called as ``progress(bytes_read, total_bytes)`` while reading.

    Raises
    ------
    RunNotFoundError
        No such path.
    RecordingFormatError
        Not MCAP, corrupt, unsupported rosbag2 storage, or a message that does not decode.

    """
    fields = None
    if signals is not None:
        fields = {}
        for name in signals:
            topic, field, _, _ = SIGNALS[name]
            fields.setdefault(topic, set()).add(field)
        if controller_state:
            fields.update({t: {'position'} for t in names.CONTROLLER_STATE_TOPICS})
        if topics is None:
            topics = list(fields)
    wanted = list(topics) if topics is not None else list(names.step_topics(imu=True,
                                                                            state=True))
    runs, path = _read(path, wanted, progress, fields)
    merged = _merged(runs, wanted)
    signals = {}
    for name, (topic, *_) in SIGNALS.items():
        if topic in merged:
            sig = _signal(name, merged[topic])
            if sig is not None:
                signals[name] = sig
    for g in GEARS:
        topic = names.controller_state_topic(g)
        if topic in merged:
            signals.update(_controller_signals(topic, g, merged[topic]))
    metadata: dict[str, Mapping[str, str]] = {}
    for r in reversed(runs):  # the first file's records win
        metadata.update(r.metadata)
    config = None
    try:
        config = json.loads(metadata.get('gear_hil', {}).get('config', 'null'))
    except json.JSONDecodeError:
        config = None
    return Run(path=path, signals=MappingProxyType(signals),
               topics=MappingProxyType({t: _arrays(c) for t, c in merged.items()}),
               metadata=MappingProxyType(metadata),
               config=MappingProxyType(config) if isinstance(config, dict) else None,
               finished=all(r.finished for r in runs),
               decoders=MappingProxyType({t: c.decoders for t, c in merged.items()}))


# --------------------------------------------------------------------------- statistics

@dataclass(frozen=True, eq=False)
class Stats:
    """Statistics of one signal after the settling time.

    Attributes
    ----------
    name, unit : str
    n : int
        Samples analysed.
    rms, peak, crest : float
        RMS about zero, max |x|, peak / RMS (NaN when the RMS is 0).
    psd_freq_hz, psd : ndarray
        Welch PSD (unit^2/Hz) and its frequencies.
    psd_peak_hz : float
        Frequency of the PSD maximum above 0 Hz (NaN if none).

    """

    name: str
    unit: str
    n: int
    rms: float
    peak: float
    crest: float
    psd_freq_hz: np.ndarray
    psd: np.ndarray
    psd_peak_hz: float


def statistics(sig: Signal, settle_s: float, fs_hz: float | None,
               psd_segment_s: float = PSD_SEGMENT_S) -> Stats:
    """RMS, peak, crest and Welch PSD of ``sig`` from ``settle_s`` on (PSD needs ``fs_hz``).

    Raises
    ------
    ValueError
        No sample at or after ``settle_s``.

    """
    x = sig.after(settle_s).values
    if not len(x):
        raise ValueError(f'{sig.name}: no sample at or after {settle_s:g} s')
    rms = math.sqrt(float(np.dot(x, x)) / len(x))
    peak = float(max(np.max(x), -np.min(x)))
    freq = psd = np.zeros(0)
    peak_hz = math.nan
    if fs_hz is not None and len(x) > 1:
        nper = min(len(x), int(round(psd_segment_s * fs_hz)))
        mean = float(np.mean(x))

        def minus_mean(segment):  # the window's mean, not each segment's (see the docstring)
            return segment - mean

        freq, psd = sps.welch(x, fs=fs_hz, window='hann', nperseg=nper, noverlap=nper // 2,
                              detrend=minus_mean, scaling='density')
        if len(psd) > 1:
            peak_hz = float(freq[1 + int(np.argmax(psd[1:]))])
    return Stats(sig.name, sig.unit, len(x), rms, peak, peak / rms if rms > 0 else math.nan,
                 freq, psd, peak_hz)


def _sample_rate(run: Run) -> tuple[float | None, str | None]:
    """Return the uniform sample rate of the accelerations, or (None, why not)."""
    sig = run.signals.get('bounce_accel') or next(iter(run.signals.values()), None)
    if sig is None or len(sig) < 2:
        return None, 'fewer than two samples'
    steps = np.diff(sig.stamp_ns)
    if steps.min() <= 0 or steps.max() - steps.min() > 1:  # stamps are whole ns: +-1 ns
        return None, 'samples are not uniformly spaced (lost or repeated messages)'
    return 1e9 * (len(steps)) / float(sig.stamp_ns[-1] - sig.stamp_ns[0]), None


@dataclass(frozen=True, eq=False)
class Analysis:
    """The statistics table of a run (:func:`analyze`).

    Attributes
    ----------
    settle_s : float
        Time excluded at the start.
    fs_hz : float or None
        Uniform sample rate (None if the samples are not uniform).
    stats : mapping of str to Stats
        Per response key of :data:`RESPONSES` whose signal was loaded.
    comfort : mapping of str to iso2631.RideComfort
        ISO 2631-1 metrics of ``bounce_accel`` (Wk), ``pitch_accel`` and ``roll_accel``
        (We); empty when they cannot be computed.
    comfort_note : str or None
        Why ``comfort`` is empty.
    psd_segment_s : float
        Welch segment length used.
    controller : mapping of str to mapping of str to float
        Per gear with a recorded controller state (contract v1.2): ``rms.<term>`` for each
        of its terms (RMS about zero over its finite samples after settling; NaN if it has
        none), ``<term>.left_out_share`` for a term with samples left out (the fraction
        that was NaN or infinite: a law's terms are NaN whenever the safety layer decided
        the command), ``saturated_share`` and ``safe_position_share`` (the fraction of
        samples with that term 1) and ``samples``.

    """

    settle_s: float
    fs_hz: float | None
    stats: Mapping[str, Stats]
    comfort: Mapping[str, iso2631.RideComfort]
    comfort_note: str | None
    psd_segment_s: float
    controller: Mapping[str, Mapping[str, float]]

    def nested(self, metric: str) -> dict:
        """One metric (``rms``, ``peak``, ``crest`` or ``psd_peak_hz``) per response.

        Nested as ``gear-hil simulate --json`` nests it: ``strut_travel``: {gear: value}.
        """
        return _nest({key: float(getattr(st, metric)) for key, st in self.stats.items()})


def _nest(flat: Mapping[str, float]) -> dict:
    out: dict = {}
    for key, value in flat.items():
        head, _, gear = key.partition('.')
        if gear:
            out.setdefault(head, {})[gear] = value
        else:
            out[key] = value
    return out


def _controller_table(run: Run, settle: float) -> dict[str, dict[str, float]]:
    """Return the per-gear controller state statistics of :attr:`Analysis.controller`."""
    out: dict[str, dict[str, float]] = {}
    for g in GEARS:
        prefix = controller_signal(g, '')
        terms = {n[len(prefix):]: sig.after(settle).values for n, sig in run.signals.items()
                 if n.startswith(prefix)}
        if not terms or not len(next(iter(terms.values()))):
            continue
        row: dict[str, float] = {'samples': len(next(iter(terms.values())))}
        for term, x in terms.items():
            finite = np.isfinite(x)
            kept = x[finite] if not finite.all() else x
            row[f'rms.{term}'] = (math.sqrt(float(np.dot(kept, kept)) / len(kept))
                                  if len(kept) else math.nan)
            if len(kept) < len(x):  # NaN while the safety layer decided: left out
                row[f'{term}.left_out_share'] = 1.0 - len(kept) / len(x)
        for flag in ('saturated', 'safe_position'):
            if flag in terms:
                row[f'{flag}_share'] = float(np.mean(terms[flag] >= 0.5))
        out[g] = row
    return out


def analyze(run: Run, settle_s: float | None = None,
            psd_segment_s: float = PSD_SEGMENT_S) -> Analysis:
    """Compute the statistics table of ``run`` after ``settle_s`` (default ``run.settle_s``).

    Raises
    ------
    ValueError
        ``settle_s`` negative or not finite, or no response sample after it.

    """
    settle = run.settle_s if settle_s is None else settle_s
    if not (isinstance(settle, (int, float)) and math.isfinite(settle) and settle >= 0):
        raise ValueError(f'settle_s must be a finite number >= 0, got {settle!r}')
    fs, why = _sample_rate(run)
    stats = {key: statistics(run.signals[name], settle, fs, psd_segment_s)
             for key, name in RESPONSES.items() if name in run.signals}
    comfort: dict[str, iso2631.RideComfort] = {}
    if fs is not None and fs <= 2 * iso2631.WK.f2_hz:
        why = (f'sample rate {fs:g} Hz is not above {2 * iso2631.WK.f2_hz:g} Hz, which the '
               'ISO 2631-1 band limit of 100 Hz needs')
    elif fs is not None:
        for key, w in (('bounce_accel', iso2631.WK), ('pitch_accel', iso2631.WE),
                       ('roll_accel', iso2631.WE)):
            if key in run.signals:
                sig = run.signals[key]
                skip = int(np.searchsorted(sig.stamp_ns, int(round(settle * 1e9))))
                if skip >= len(sig):
                    raise ValueError(f'{key}: no sample at or after {settle:g} s')
                comfort[key] = iso2631.comfort(sig.values, fs, w, skip=skip)
    controller = {g: MappingProxyType(row) for g, row in _controller_table(run, settle).items()}
    return Analysis(float(settle), fs, MappingProxyType(stats), MappingProxyType(comfort),
                    None if comfort else why or 'no fuselage acceleration recorded',
                    psd_segment_s, MappingProxyType(controller))


def rms_table(path: str | Path, settle_s: float) -> dict:
    """RMS after ``settle_s`` of the fuselage responses and strut travel of a recording.

    The keys are those of ``gear-hil simulate --json``'s ``rms`` without ``active_force``
    (see :func:`analyze` for that one).
    """
    run = load(path, signals=RESPONSES.values())
    flat = {}
    for key, name in RESPONSES.items():
        if name in run.signals and not key.startswith('active_force.'):
            flat[key] = statistics(run[name], settle_s, None).rms
    return _nest(flat)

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

"""The report's figures, after the paper's Figures 3-13, drawn with matplotlib (pure: no rclpy).

Runway profile, fuselage accelerations and displacements, strut travel (passive and active
overlaid: one active run, or several, each with its label) and Welch PSDs of the
accelerations, from :class:`gear_hil.analysis.runs.Recording` objects. Figures use
matplotlib's object API (``matplotlib.figure.Figure``, rendered by Agg): no pyplot, no
global backend state. Every file is opened in exclusive-creation mode: nothing is ever
overwritten.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import cycle
from pathlib import Path
from typing import Mapping, TYPE_CHECKING, Union

from gear_hil.analysis.runs import ReportError, ReportOptions
from gear_hil.base.gears import GEARS
import numpy as np

if TYPE_CHECKING:
    from gear_hil.analysis.runs import Recording
    from gear_hil.analysis.signals import Signal

PASSIVE_LABEL = 'passive landing gear'
ACTIVE_LABEL = 'active landing gear'
#: Colours of the active runs in order (the passive run is C0).
ACTIVE_COLOURS = ('C3', 'C2', 'C1', 'C4', 'C5', 'C6')
#: One active run, or several by label.
Actives = Union['Recording', Mapping[str, 'Recording']]
GEAR_LABELS = {'nose': 'nose', 'left_main': 'left main', 'right_main': 'right main'}

#: The time-history figures of one run pair, after the paper's Figures 4-10:
#: (file stem, paper figure number, title, [(signal, y label, panel title)]).
TIME_FIGURES = (
    ('fig04_bounce_accel', 4, 'Fuselage bounce acceleration',
     [('bounce_accel', 'bounce acceleration (m/s²)', None)]),
    ('fig05_pitch_accel', 5, 'Fuselage pitch acceleration',
     [('pitch_accel', 'pitch acceleration (rad/s²)', None)]),
    ('fig06_roll_accel', 6, 'Fuselage roll acceleration',
     [('roll_accel', 'roll acceleration (rad/s²)', None)]),
    ('fig07_bounce_disp', 7, 'Fuselage bounce displacement',
     [('bounce_disp', 'bounce displacement (m)', None)]),
    ('fig08_pitch_disp', 8, 'Fuselage pitch displacement',
     [('pitch_disp', 'pitch displacement (rad)', None)]),
    ('fig09_roll_disp', 9, 'Fuselage roll displacement',
     [('roll_disp', 'roll displacement (rad)', None)]),
    ('fig10_strut_travel', 10, 'Shock-strut travel',
     [(f'strut_travel.{g}', 'strut travel (m)', f'{GEAR_LABELS[g]} gear') for g in GEARS]),
)

#: The accelerations whose PSDs are plotted: (response key of the analysis, label, unit).
PSD_SIGNALS = (('bounce_accel', 'bounce acceleration', '(m/s²)²/Hz'),
               ('pitch_accel', 'pitch acceleration', '(rad/s²)²/Hz'),
               ('roll_accel', 'roll acceleration', '(rad/s²)²/Hz'))

#: Figures 11-13 of the paper: one panel per scenario (file stem, number, title, signal,
#: y label). The paper shows one strut; we show the left main gear's.
GRADE_FIGURES = (
    ('fig11_accel_by_grade', 11, 'Fuselage bounce acceleration by runway grade',
     'bounce_accel', 'bounce acceleration (m/s²)'),
    ('fig12_disp_by_grade', 12, 'Fuselage bounce displacement by runway grade',
     'bounce_disp', 'bounce displacement (m)'),
    ('fig13_strut_by_grade', 13, 'Left-main shock-strut travel by runway grade',
     'strut_travel.left_main', 'strut travel (m)'),
)


@dataclass(frozen=True)
class FigureFile:
    """A written figure: its path, the paper figure it mirrors (or None), a caption."""

    path: Path
    number: int | None
    caption: str
    title: str = ''

    @property
    def label(self) -> str:
        """``Figure 4`` after the paper's numbering, else the title."""
        if self.number is not None:
            return f'Figure {self.number}'
        return self.title or self.path.stem


def _new_figure(n_panels: int, options: ReportOptions, width_in: float = 8.0):
    """Return a figure of ``n_panels`` stacked axes with fixed margins (in inches).

    Fixed margins instead of a layout engine: constrained layout costs seconds per
    figure on log axes and the labels here have known sizes.
    """
    from matplotlib.figure import Figure

    panel, top, bottom, gap = 2.2, 0.65, 0.6, 0.55
    height = top + bottom + n_panels * panel + (n_panels - 1) * gap
    fig = Figure(figsize=(width_in, height), dpi=options.dpi)
    axes = fig.subplots(n_panels, 1, sharex=True, squeeze=False)[:, 0]
    fig.subplots_adjust(left=1.0 / width_in, right=1.0 - 0.25 / width_in,
                        bottom=bottom / height, top=1.0 - top / height, hspace=gap / panel)
    return fig, axes


def save_figure(fig, path: Path, dpi: int) -> None:
    """Write ``fig`` as a PNG at ``path``, never over an existing file (ReportError)."""
    try:
        with open(path, 'xb') as f:
            fig.savefig(f, format='png', dpi=dpi)
    except FileExistsError:
        raise ReportError(f'{path}: exists; reports never overwrite files') from None
    except OSError as exc:
        raise ReportError(f'{path}: cannot write: {exc.strerror or exc}') from None


def _span(rec: Recording, options: ReportOptions) -> tuple[float, float]:
    t0 = options.settle_s
    return t0, min(t0 + options.window_s, rec.duration_s)


def _window(sig: Signal, t0_s: float, t1_s: float) -> Signal:
    """Return the part of ``sig`` with t0_s <= t <= t1_s (compared in whole ns)."""
    from gear_hil.analysis.signals import Signal

    stamp = sig.stamp_ns
    keep = (stamp >= round(t0_s * 1e9)) & (stamp <= round(t1_s * 1e9))
    return Signal(sig.name, sig.unit, stamp[keep], sig.values[keep])


def actives_of(active: Actives) -> dict[str, Recording]:
    """Return ``{label: recording}`` of one active run (labelled ``ACTIVE_LABEL``) or several."""
    if isinstance(active, Mapping):
        if not active:
            raise ValueError('at least one active run is needed')
        return dict(active)
    return {ACTIVE_LABEL: active}


def _which(actives: Mapping[str, Recording]) -> str:
    """Return 'active' for one active run, else its labels, for captions."""
    return 'active' if list(actives) == [ACTIVE_LABEL] else ', '.join(actives)


def _overlay(ax, passive: Signal, actives: Mapping[str, Signal], ylabel: str) -> None:
    ax.plot(passive.time_s, passive.values, lw=0.8, color='C0', label=PASSIVE_LABEL)
    for (label, sig), colour in zip(actives.items(), cycle(ACTIVE_COLOURS)):
        ax.plot(sig.time_s, sig.values, lw=0.8, color=colour, alpha=0.85, label=label)
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3)
    ax.legend(loc='upper right', fontsize='small')


def write_runway_figure(passive: Recording, active: Actives, out_dir: Path,
                        options: ReportOptions, stem: str = 'fig03_runway_profile'
                        ) -> FigureFile:
    """Figure 3: the runway elevation under each gear over the plotted window."""
    t0, t1 = _span(passive, options)
    actives = actives_of(active)
    same = all(np.array_equal(passive[f'runway.{g}'].values, a[f'runway.{g}'].values)
               for g in GEARS for a in actives.values())
    fig, (ax,) = _new_figure(1, options)
    for i, g in enumerate(GEARS):
        s = _window(passive[f'runway.{g}'], t0, t1)
        ax.plot(s.time_s, s.values, lw=0.8, color=f'C{i}', label=f'{GEAR_LABELS[g]} track')
    ax.set_ylabel('runway elevation (m)')
    ax.set_xlabel('time (s)')
    ax.grid(True, lw=0.3)
    ax.legend(loc='upper right', fontsize='small')
    fig.suptitle(f'Figure 3 - Runway profile ({passive.describe()})')
    path = out_dir / f'{stem}.png'
    save_figure(fig, path, options.dpi)
    note = (('the same in both runs' if len(actives) == 1 else 'the same in every run')
            if same else 'of the passive run; an active run had a different runway')
    return FigureFile(path, 3, f'Runway elevation under the three gears, {t0:g}-{t1:g} s '
                      f'({note}).')


def write_time_figures(passive: Recording, active: Actives, out_dir: Path,
                       options: ReportOptions) -> tuple[FigureFile, ...]:
    """Figures 4-10: responses over the plotted window, passive and active overlaid."""
    t0, t1 = _span(passive, options)
    actives = actives_of(active)
    out = []
    for stem, number, title, panels in TIME_FIGURES:
        fig, axes = _new_figure(len(panels), options)
        for ax, (signal, ylabel, panel_title) in zip(axes, panels):
            _overlay(ax, _window(passive[signal], t0, t1),
                     {label: _window(a[signal], t0, t1) for label, a in actives.items()},
                     ylabel)
            if panel_title:
                ax.set_title(panel_title, fontsize='medium')
        axes[-1].set_xlabel('time (s)')
        fig.suptitle(f'Figure {number} - {title} ({passive.describe()})')
        path = out_dir / f'{stem}.png'
        save_figure(fig, path, options.dpi)
        out.append(FigureFile(path, number, f'{title}, passive and {_which(actives)}, '
                              f'{t0:g}-{t1:g} s.'))
    return tuple(out)


def has_psd(rec: Recording) -> bool:
    """Whether the analysis gave PSDs of the accelerations (it needs uniform samples)."""
    return all(key in rec.stats.stats and len(rec.stats.stats[key].psd) > 1
               for key, _, _ in PSD_SIGNALS)


def write_psd_figure(passive: Recording, active: Actives, out_dir: Path,
                     options: ReportOptions, stem: str = 'psd_accel') -> FigureFile:
    """Welch PSDs of the three fuselage accelerations, passive and active (log-log).

    The PSDs are the analysis's (:attr:`Recording.stats`). Raises ReportError when a run
    has none (see :func:`has_psd`).
    """
    from matplotlib.ticker import LogLocator, NullLocator

    actives = actives_of(active)
    runs = [(passive, PASSIVE_LABEL, 'C0'),
            *((a, label, c) for (label, a), c in zip(actives.items(), cycle(ACTIVE_COLOURS)))]
    for rec, _, _ in runs:
        if not has_psd(rec):
            raise ReportError(f'{rec.run.path}: no PSD (samples not uniformly spaced)')
    segment_s = passive.stats.psd_segment_s
    fig, axes = _new_figure(len(PSD_SIGNALS), options)
    f_max = 0.0
    for ax, (key, label, unit) in zip(axes, PSD_SIGNALS):
        for rec, name, color in runs:
            st = rec.stats.stats[key]
            keep = st.psd_freq_hz > 0.0
            ax.loglog(st.psd_freq_hz[keep], st.psd[keep], lw=0.8, color=color, label=name)
            f_max = max(f_max, float(st.psd_freq_hz[-1]))
        ax.yaxis.set_minor_locator(NullLocator())  # minor log ticks cost seconds to lay out
        ax.xaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
        ax.set_ylabel(f'PSD ({unit})')
        ax.set_title(label, fontsize='medium')
        ax.grid(True, lw=0.3)
        ax.legend(loc='lower left', fontsize='small')
    axes[-1].set_xlabel('frequency (Hz)')
    axes[-1].set_xlim(1.0 / segment_s, min(100.0, f_max))
    fig.suptitle(f'PSD of the fuselage accelerations ({passive.describe()})')
    path = out_dir / f'{stem}.png'
    save_figure(fig, path, options.dpi)
    return FigureFile(path, None, f'Welch PSD of the fuselage accelerations after '
                      f'{passive.stats.settle_s:g} s ({segment_s:g} s Hann segments, 50 % '
                      f'overlap, as `gear-hil analyze`), passive and {_which(actives)}.', 'PSD')


def write_grade_figures(pairs: Mapping[str, tuple[Recording, Recording]], out_dir: Path,
                        options: ReportOptions) -> tuple[FigureFile, ...]:
    """Figures 11-13: one panel per scenario (label -> (passive, active) recordings)."""
    if not pairs:
        raise ValueError('write_grade_figures needs at least one scenario')
    out = []
    t0, t1 = _span(next(iter(pairs.values()))[0], options)
    for stem, number, title, signal, ylabel in GRADE_FIGURES:
        fig, axes = _new_figure(len(pairs), options)
        for ax, (label, (passive, active)) in zip(axes, pairs.items()):
            _overlay(ax, _window(passive[signal], t0, t1),
                     {ACTIVE_LABEL: _window(active[signal], t0, t1)}, ylabel)
            ax.set_title(label, fontsize='medium')
        axes[-1].set_xlabel('time (s)')
        fig.suptitle(f'Figure {number} - {title}')
        path = out_dir / f'{stem}.png'
        save_figure(fig, path, options.dpi)
        out.append(FigureFile(path, number, f'{title} ({"; ".join(pairs)}), passive and '
                              f'active, {t0:g}-{t1:g} s.'))
    return tuple(out)


def write_pair_figures(passive: Recording, active: Actives, out_dir: Path,
                       options: ReportOptions) -> tuple[FigureFile, ...]:
    """Figures 3-10 and, when every run has them, the acceleration PSDs.

    ``active`` is one active run, or several by label (one report of passive, the PID and
    a law): every figure overlays them all.
    """
    figures = (write_runway_figure(passive, active, out_dir, options),
               *write_time_figures(passive, active, out_dir, options))
    if has_psd(passive) and all(has_psd(a) for a in actives_of(active).values()):
        figures += (write_psd_figure(passive, active, out_dir, options),)
    return figures

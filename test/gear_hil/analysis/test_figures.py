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

"""Tests of gear_hil.analysis.figures: the report's PNG figures after the paper's."""

from dataclasses import replace
from pathlib import Path

from gear_hil.analysis.figures import (actives_of, FigureFile, GRADE_FIGURES, has_psd,
                                       TIME_FIGURES, write_grade_figures, write_pair_figures,
                                       write_psd_figure)
from gear_hil.analysis.runs import analysed, ReportError, ReportOptions, simulated_run
from gear_hil.base.params import from_mapping
from gear_hil.sim.simulate import SimConfig, simulate
import pytest

OPTIONS = ReportOptions(settle_s=1.0, window_s=1.0, dpi=30)


def _pair():
    recs = []
    for mode in ('passive', 'active'):
        cfg = from_mapping(SimConfig, {'mode': mode, 'dt_s': 0.005, 'duration_s': 2.0,
                                       'settle_s': 1.0})
        recs.append(analysed(simulated_run(cfg, simulate(cfg, keep=True)), 1.0))
    return tuple(recs)


@pytest.fixture(scope='module')
def pair():
    """Return a passive and an active offline run of the same runway, analysed after 1 s."""
    return _pair()


def test_a_pair_gives_figures_3_to_10_and_the_psds(pair, tmp_path, png_size):
    assert has_psd(pair[0]) and has_psd(pair[1])
    figures = write_pair_figures(*pair, tmp_path, OPTIONS)
    assert [f.number for f in figures] == [3, *(f[1] for f in TIME_FIGURES), None]
    assert [f.label for f in figures][-1] == 'PSD'
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f.path.name for f in figures)
    for fig in figures:
        (width, height), _ = png_size(fig.path)
        assert width >= 200 and height >= 100, fig.path
    assert 'the same in both runs' in figures[0].caption and '1-2 s' in figures[0].caption
    with pytest.raises(ReportError, match='exists; reports never overwrite files'):
        write_pair_figures(*pair, tmp_path, OPTIONS)


def test_grade_figures_have_one_panel_per_scenario(pair, tmp_path):
    figures = write_grade_figures({'grade X': pair, 'grade Y': pair}, tmp_path, OPTIONS)
    assert [f.number for f in figures] == [f[1] for f in GRADE_FIGURES]
    assert all('(grade X; grade Y)' in f.caption for f in figures)
    with pytest.raises(ValueError, match='at least one scenario'):
        write_grade_figures({}, tmp_path, OPTIONS)


def test_no_psd_figure_without_psds(pair, tmp_path):
    # The analysis gives no PSD of samples that are not uniformly spaced.
    no_psd = replace(pair[0], stats=replace(pair[0].stats, stats={}))
    assert not has_psd(no_psd)
    with pytest.raises(ReportError, match='no PSD'):
        write_psd_figure(no_psd, pair[1], tmp_path, OPTIONS)


def test_a_figure_is_labelled_by_its_paper_number_else_its_title():
    assert FigureFile(Path('a.png'), 4, 'c').label == 'Figure 4'
    assert FigureFile(Path('a.png'), None, 'c', 'PSD').label == 'PSD'
    assert FigureFile(Path('a.png'), None, 'c').label == 'a'


def test_several_active_runs_are_overlaid_in_every_figure(pair, tmp_path):
    passive, active = pair
    figures = write_pair_figures(passive, {'pid': active, 'law': active}, tmp_path, OPTIONS)
    assert [f.number for f in figures] == [3, *(f[1] for f in TIME_FIGURES), None]
    assert 'the same in every run' in figures[0].caption
    assert all('passive and pid, law' in f.caption for f in figures[1:])
    with pytest.raises(ValueError, match='at least one active run'):
        actives_of({})
    assert list(actives_of(active)) == ['active landing gear']

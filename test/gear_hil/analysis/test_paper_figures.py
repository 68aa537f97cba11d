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

"""Tests of gear_hil.analysis.paper_figures: the sweep figure and the page's figure names."""

from gear_hil.analysis.figures import GRADE_FIGURES, TIME_FIGURES
from gear_hil.analysis.paper_figures import (FIGURE_NAMES, SENSITIVITY_FIGURE, SIZING_FIGURE,
                                             write_sensitivity_figure, write_sizing_figure)
from gear_hil.analysis.runs import ReportError, ReportOptions
import pytest


def test_the_figure_names_are_every_figure_the_page_embeds():
    assert FIGURE_NAMES[0] == 'fig03_runway_profile.png'
    assert len(FIGURE_NAMES) == len(set(FIGURE_NAMES)) == \
        1 + len(TIME_FIGURES) + 1 + len(GRADE_FIGURES) + 2
    assert 'psd_accel.png' in FIGURE_NAMES and FIGURE_NAMES[-2:] == \
        (f'{SENSITIVITY_FIGURE}.png', f'{SIZING_FIGURE}.png')


def test_the_sensitivity_figure_skips_diverged_points_and_never_overwrites(fake, tmp_path):
    study, _ = fake('raises')                              # ka x10 and ki x0.1 diverged
    fig = write_sensitivity_figure(study, tmp_path, ReportOptions(dpi=30))
    assert fig.path == tmp_path / 'sensitivity_d18.png' and fig.number is None
    assert fig.path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert fig.label == 'Sensitivity' and 'over 2 seeds' in fig.caption
    with pytest.raises(ReportError, match='exists; reports never overwrite files'):
        write_sensitivity_figure(study, tmp_path, ReportOptions(dpi=30))


@pytest.mark.parametrize('case', ['laws', 'laws_unstable'])
def test_the_sizing_figure_is_drawn_from_the_points_that_ran(fake_laws, tmp_path, case):
    # 'laws_unstable': the skyhook diverged at every size, and the PID at the largest.
    study, _, laws = fake_laws(case)
    fig = write_sizing_figure(laws, study.seeds, tmp_path, ReportOptions(dpi=30))
    assert fig.path == tmp_path / 'valve_sizing.png' and fig.number is None
    assert fig.path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert fig.label == 'Valve sizing' and 'over 3 seeds' in fig.caption
    with pytest.raises(ReportError, match='exists; reports never overwrite files'):
        write_sizing_figure(laws, study.seeds, tmp_path, ReportOptions(dpi=30))

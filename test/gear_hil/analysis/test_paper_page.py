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

"""Tests of gear_hil.analysis.paper_page: the page's template, its text, its overwrite rule."""

from pathlib import Path
import re
import string

import gear_hil
from gear_hil.analysis.paper_page import (check_targets, is_generated, MARKER, page_phrases,
                                          PaperCommandError, results_markdown, TEMPLATE, template)
import pytest

DATA = Path(__file__).parent / 'data'
CASES = ('raises', 'lowers', 'one_seed')
# As conftest.py's FAKE_COMMAND and FAKE_PAGE_DIR.
COMMAND = 'gear-hil paper --seeds X'
PAGE_DIR = Path('/fake/docs')


def _placeholders(text):
    found = set()
    for m in string.Template.pattern.finditer(text):
        assert m.group('invalid') is None, text[m.start():m.start() + 40]
        if m.group('named') or m.group('braced'):
            found.add(m.group('named') or m.group('braced'))
    return found


@pytest.mark.parametrize('case', CASES)
def test_the_template_fills_every_placeholder_and_nothing_else(fake, case):
    study, figures = fake(case)
    phrases = page_phrases(study, figures, PAGE_DIR, COMMAND)
    assert _placeholders(template().template) == set(phrases)
    assert all(isinstance(v, str) for v in phrases.values())
    text = results_markdown(study, figures, PAGE_DIR, COMMAND)
    assert not re.search(r'\$\{?[A-Za-z_]', text)         # no placeholder left
    assert text.splitlines()[0] == MARKER


@pytest.mark.parametrize('case', CASES)
def test_the_page_is_what_the_f_string_code_wrote(fake, case, monkeypatch):
    # data/results_<case>.md: the page of the same made-up study, written by the
    # f-string code the template replaced; the template gives it byte for byte.
    monkeypatch.setattr(gear_hil, '__version__', '0.0.test')
    study, figures = fake(case)
    expected = (DATA / f'results_{case}.md').read_text(encoding='utf-8')
    assert results_markdown(study, figures, PAGE_DIR, COMMAND) == expected


def test_the_template_is_package_data():
    # setup.py ships gear_hil/analysis/templates/*.tmpl (package_data), and MANIFEST.in
    # puts it in an sdist.
    root = Path(__file__).parents[3]
    path = Path(gear_hil.__file__).parent / 'analysis' / Path(*TEMPLATE)
    assert path.is_file() and path.name.endswith('.tmpl')
    setup = (root / 'setup.py').read_text(encoding='utf-8')
    assert "package_data={'gear_hil.analysis': ['templates/*.tmpl']}" in setup
    assert 'recursive-include gear_hil/analysis/templates *.tmpl' in \
        (root / 'MANIFEST.in').read_text(encoding='utf-8')


def test_the_overwrite_rule(page, tmp_path):
    # Its own page (marker line) may be replaced, with its figures; nothing else without
    # --force.
    check_targets(page['out'], page['figures'], force=False)
    foreign = tmp_path / 'results.md'
    foreign.write_text('# hand-written results\n')
    with pytest.raises(PaperCommandError, match='no marker line'):
        check_targets(foreign, tmp_path / 'figures', force=False)
    check_targets(foreign, tmp_path / 'figures', force=True)
    with pytest.raises(PaperCommandError, match='--figures: .*fig03_runway_profile.png exists'):
        check_targets(tmp_path / 'new.md', page['figures'], force=False)
    with pytest.raises(PaperCommandError, match='does not exist'):
        check_targets(tmp_path / 'no' / 'r.md', tmp_path / 'figures', force=False)
    # A generated page does not license replacing same-named files in another folder.
    mine = tmp_path / 'my-figures'
    mine.mkdir()
    (mine / 'psd_accel.png').write_bytes(b'my own plot')
    with pytest.raises(PaperCommandError, match='psd_accel.png exists and is not embedded'):
        check_targets(page['out'], mine, force=False)
    check_targets(page['out'], mine, force=True)
    assert (mine / 'psd_accel.png').read_bytes() == b'my own plot'


def test_is_generated_reads_only_the_first_line(tmp_path):
    page = tmp_path / 'r.md'
    assert not is_generated(page)                         # no such file
    page.write_text(f'{MARKER}\r\n# Results\n', encoding='utf-8')
    assert is_generated(page)
    page.write_text(f'# Results\n{MARKER}\n', encoding='utf-8')
    assert not is_generated(page)

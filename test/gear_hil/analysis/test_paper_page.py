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

import ast
from pathlib import Path
import re
import string

import gear_hil
from gear_hil.analysis import paper_page
from gear_hil.analysis.paper_page import (check_targets, is_generated, MARKER, page_phrases,
                                          PaperCommandError, parse_phrases, PHRASES, phrases,
                                          results_markdown, TEMPLATE, template)
import pytest

DATA = Path(__file__).parent / 'data'
CASES = ('raises', 'lowers', 'one_seed', 'stiffer')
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
    # f-string code the template and its phrases replaced (one sentence corrected since,
    # conftest.py); the template and the phrases give it byte for byte.
    monkeypatch.setattr(gear_hil, '__version__', '0.0.test')
    study, figures = fake(case)
    expected = (DATA / f'results_{case}.md').read_text(encoding='utf-8')
    assert results_markdown(study, figures, PAGE_DIR, COMMAND) == expected


LAW_CASES = ('laws', 'laws_unstable', 'laws_own_valve')


@pytest.mark.parametrize('case', LAW_CASES)
def test_the_laws_section_fills_its_placeholder_and_embeds_the_sizing_figure(fake_laws, case):
    study, figures, laws = fake_laws(case)
    phrases = page_phrases(study, figures, PAGE_DIR, COMMAND, laws)
    assert _placeholders(template().template) == set(phrases)
    text = results_markdown(study, figures, PAGE_DIR, COMMAND, laws)
    assert not re.search(r'\$\{?[A-Za-z_]', text)
    section = text[text.index('## Beyond the paper'):text.index('## Figures')]
    assert '![Valve sizing](figures/valve_sizing.png)' in section
    assert 'valve_sizing.png' not in text[text.index('## Figures'):]
    # Without a laws study the page is the paper's alone, as before.
    assert page_phrases(study, figures, PAGE_DIR, COMMAND)['laws'] == ''


@pytest.mark.parametrize('case', LAW_CASES)
def test_the_laws_section_is_its_reviewed_text(fake_laws, case, monkeypatch):
    # data/results_<case>.md: the page of a made-up laws study (conftest.py), read through
    # when the section was written; any change to its text shows here.
    monkeypatch.setattr(gear_hil, '__version__', '0.0.test')
    expected = (DATA / f'results_{case}.md').read_text(encoding='utf-8')
    assert results_markdown(*fake_laws(case)[:2], PAGE_DIR, COMMAND,
                            fake_laws(case)[2]) == expected


def test_the_laws_advice_names_the_best_per_gear_law_and_its_numbers(fake_laws):
    study, figures, laws = fake_laws('laws')
    text = results_markdown(study, figures, PAGE_DIR, COMMAND, laws)
    advice = next(ln for ln in text.splitlines() if ln.startswith('**Which law to use.**'))
    d = laws.scenario('D')
    best = max(('pid', 'skyhook', 'compensated-skyhook'),
               key=lambda law: d.reduction(law, 'bounce_accel').mean())
    assert f'`{best}` is the best per-gear law' in advice
    assert f'by {d.reduction(best, "bounce_accel").mean():.1f} %' in advice
    lqr = d.reduction('lqr', 'bounce_accel').mean()
    assert f'`lqr`, the centralised reference, cuts bounce acceleration by {lqr:.1f} %' in advice
    # The made-up valve sizing: lqr reaches the paper at the smallest valve, the
    # compensated-skyhook on the way, the others never.
    assert '`lqr` at 10 kN or less' in text and '`compensated-skyhook` reaches it at about' \
        in text and '`skyhook` not within 80 kN' in text


def test_every_phrase_is_used_and_the_cases_take_every_alternative(fake, fake_laws,
                                                                   monkeypatch):
    # Each alternative the page can say is a phrase of its own, so the made-up studies
    # between them take every branch of every choice when they use every phrase.
    used = set()
    real = paper_page.phrase

    def recording(name, **fields):
        used.add(name)
        return real(name, **fields)

    monkeypatch.setattr(paper_page, 'phrase', recording)
    for case in CASES:
        results_markdown(*fake(case), PAGE_DIR, COMMAND)
    for case in LAW_CASES:
        study, figures, laws = fake_laws(case)
        results_markdown(study, figures, PAGE_DIR, COMMAND, laws)
    assert used == set(phrases())


def test_the_phrases_are_templates():
    for name, phrase in phrases().items():
        _placeholders(phrase.template)                    # no invalid $
        assert not phrase.template.endswith('\n'), name
    assert phrases()['spread.seeds'].template.startswith(' One draw')
    assert phrases()['peaks.not_below'].template == ''


def test_no_prose_is_left_in_the_code_that_writes_the_page():
    # Its strings (docstrings aside) are phrase names, keys, separators and number formats:
    # none holds two words in a row.
    tree = ast.parse(Path(paper_page.__file__).read_text(encoding='utf-8'))
    writers = [f for f in tree.body if isinstance(f, ast.FunctionDef) and f.name in (
        '_raise_or_cut', '_range_phrase', '_setting', 'discussion_phrases', '_reach',
        'laws_phrases', 'page_phrases', 'results_markdown')]
    assert len(writers) == 8
    docstrings = {id(f.body[0].value) for w in writers for f in ast.walk(w)
                  if isinstance(f, ast.FunctionDef) and isinstance(f.body[0], ast.Expr)}
    strings = [n.value for w in writers for n in ast.walk(w) if isinstance(n, ast.Constant)
               and isinstance(n.value, str) and id(n) not in docstrings]
    assert 'direction.some_raise' in strings and '; ' in strings
    prose = [s for s in strings if re.search(r'[A-Za-z]{2,} +[A-Za-z]{2,}', s)]
    assert not prose


def test_parse_phrases():
    text = ('Commentary [not.a.section]\n\n[a]\nfirst ${x}\n\n[b]\n\n[c]\n  two\n\n lines\n'
            '[d]')
    found = {k: v.template for k, v in parse_phrases(text).items()}
    assert found == {'a': 'first ${x}', 'b': '', 'c': '  two\n\n lines', 'd': ''}
    with pytest.raises(ValueError, match=r'\[a\] is defined twice'):
        parse_phrases('[a]\none\n[a]\ntwo\n')


def test_the_template_is_package_data():
    # setup.py ships gear_hil/analysis/templates/*.tmpl (package_data), and MANIFEST.in
    # puts them in an sdist: the page's template and its phrases.
    root = Path(__file__).parents[3]
    for parts in (TEMPLATE, PHRASES):
        path = Path(gear_hil.__file__).parent / 'analysis' / Path(*parts)
        assert path.is_file() and path.name.endswith('.tmpl')
    setup = (root / 'setup.py').read_text(encoding='utf-8')
    assert "package_data={'gear_hil.analysis': ['templates/*.tmpl']}" in setup
    assert 'recursive-include gear_hil/analysis/templates *.tmpl' in \
        (root / 'MANIFEST.in').read_text(encoding='utf-8')


def test_the_overwrite_rule(fake, tmp_path):
    # Its own page (marker line) may be replaced, with its figures; nothing else without
    # --force. The page: a made-up study's, with the two figures it embeds written.
    from gear_hil.analysis.figures import FigureFile

    docs = tmp_path / 'docs'
    (docs / 'figures').mkdir(parents=True)
    study, _ = fake('lowers')
    figures = [FigureFile(docs / 'figures' / 'fig03_runway_profile.png', 3, 'Runway.'),
               FigureFile(docs / 'figures' / 'psd_accel.png', None, 'PSD.', 'PSD')]
    for fig in figures:
        fig.path.write_bytes(b'\x89PNG figure')
    page = {'out': docs / 'results.md', 'figures': docs / 'figures'}
    page['out'].write_text(results_markdown(study, figures, docs, COMMAND), encoding='utf-8')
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

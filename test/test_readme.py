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

"""The README's headline quotes docs/results.md, the page ``gear-hil paper`` wrote."""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]


def _headline():
    text = (ROOT / 'README.md').read_text(encoding='utf-8')
    start = text.index('**Which law to use:')
    return text[start:text.index('\n\n', start)]


def test_the_headline_names_the_law_and_quotes_the_generated_page():
    headline = _headline()
    assert headline.startswith('**Which law to use: `--controller compensated-skyhook`.**')
    assert 'docs/results.md#beyond-the-paper-control-laws-that-work' in headline
    page = (ROOT / 'docs' / 'results.md').read_text(encoding='utf-8')
    assert '## Beyond the paper: control laws that work' in page
    quoted = re.findall(r'(\d+\.\d) %', headline)
    assert len(quoted) >= 10
    missing = [q for q in quoted if not re.search(rf'(?<![\d.]){re.escape(q)}( ±| %)', page)]
    assert not missing, f'README quotes numbers docs/results.md does not have: {missing}'


def test_the_advice_of_the_page_is_the_readmes():
    page = (ROOT / 'docs' / 'results.md').read_text(encoding='utf-8')
    advice = next(ln for ln in page.splitlines() if ln.startswith('**Which law to use.**'))
    assert advice.startswith('**Which law to use.** `compensated-skyhook` is the best per-gear')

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

"""Tests of gear_hil.base.tables: the one way markdown tables are written."""

from gear_hil.base.tables import markdown_table
import pytest


def test_a_table_is_header_separator_and_rows():
    assert markdown_table(('a', 'b'), [('1', '2'), ('3', '4')]) == \
        '| a | b |\n| --- | --- |\n| 1 | 2 |\n| 3 | 4 |'
    assert markdown_table(['only'], []) == '| only |\n| --- |'


def test_empty_cells_as_the_pages_write_them():
    # '' keeps its padding ('|  |'), None is written '| |'.
    assert markdown_table(('a', 'b', 'c'), [('x', '', None)]).splitlines()[2] == '| x |  | |'


def test_cells_are_written_as_given():
    assert markdown_table(('a',), [('l \\|l\\|',)]).endswith('| l \\|l\\| |')
    rows = ((str(i), str(2 * i)) for i in range(2))      # any iterable of rows
    assert markdown_table(('a', 'b'), rows).endswith('| 0 | 0 |\n| 1 | 2 |')


def test_alignment_letters():
    assert markdown_table(('a', 'b', 'c', 'd'), [], align='-lrc').splitlines()[1] == \
        '| --- | :--- | ---: | :---: |'


def test_a_row_or_alignment_of_the_wrong_width_is_refused():
    with pytest.raises(ValueError, match='2 cells, the header 3'):
        markdown_table(('a', 'b', 'c'), [('1', '2')])
    with pytest.raises(ValueError, match='per column'):
        markdown_table(('a', 'b'), [], align='r')
    with pytest.raises(ValueError, match='per column'):
        markdown_table(('a',), [], align='x')

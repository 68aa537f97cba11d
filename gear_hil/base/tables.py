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

"""Markdown pipe tables, written one way for every page and report (pure: no imports).

``| a | b |`` rows under a ``| --- | --- |`` separator: each cell is written as given
(no escaping: a ``|`` inside a cell must come escaped), one space either side.
"""

from __future__ import annotations

from typing import Iterable, Sequence

__all__ = ['markdown_table']

#: Separator cell of each alignment letter: ``-`` unstated, ``l`` left, ``r`` right,
#: ``c`` centred.
ALIGNMENTS = {'-': '---', 'l': ':---', 'r': '---:', 'c': ':---:'}


def _row(cells: Sequence[str | None]) -> str:
    """``| a | b |``; a None cell is written ``| |`` (one space, no padding)."""
    text = '|'
    for cell in cells:
        text += ' |' if cell is None else f' {cell} |'
    return text


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str | None]],
                   align: str | None = None) -> str:
    """Return a markdown pipe table: the header, the separator, then one line per row.

    Parameters
    ----------
    header
        The column names.
    rows
        The cells of each row, as text; every row has one cell per column. An empty
        string is an empty cell ``|  |``; None an empty cell written ``| |``.
    align
        One letter per column (see :data:`ALIGNMENTS`); None leaves every column unstated
        (``---``).

    Raises
    ------
    ValueError
        A row or ``align`` does not have one entry per column, or an unknown letter.

    """
    width = len(header)
    align = '-' * width if align is None else align
    if len(align) != width or any(a not in ALIGNMENTS for a in align):
        raise ValueError(f'align: {align!r} needs one of {"".join(ALIGNMENTS)} per column '
                         f'({width})')
    lines = [_row(header), _row([ALIGNMENTS[a] for a in align])]
    for cells in rows:
        if len(cells) != width:
            raise ValueError(f'a row has {len(cells)} cells, the header {width}: {cells!r}')
        lines.append(_row(cells))
    return '\n'.join(lines)

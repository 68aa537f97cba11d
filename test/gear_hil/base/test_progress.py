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

"""Tests of gear_hil.base.progress: drawn only on a terminal, and only for long work."""

import io

from gear_hil.base.progress import ProgressBar


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_draws_after_the_delay_on_a_terminal():
    now = [0.0]
    out = _Tty()
    bar = ProgressBar('sim', stream=out, delay_s=2.0, clock=lambda: now[0], width=10)
    bar(10, 100)
    assert out.getvalue() == ''
    now[0] = 4.0
    bar(50, 100)
    assert '\rsim [#####.....]  50% ETA    4 s' in out.getvalue()
    bar.close()
    assert out.getvalue().endswith('\n')


def test_silent_when_not_a_terminal():
    now = [10.0]
    out = io.StringIO()
    bar = ProgressBar('sim', stream=out, delay_s=0.0, clock=lambda: now[0])
    now[0] = 20.0
    bar(5, 10)
    bar.close()
    assert out.getvalue() == ''


def test_context_manager_closes_the_line_and_quiet_gives_none():
    from gear_hil.base.progress import progress_bar

    now = [0.0]
    out = _Tty()
    with ProgressBar('x', stream=out, delay_s=0.0, clock=lambda: now[0]) as bar:
        now[0] = 1.0
        bar(1, 2)
    assert out.getvalue().endswith('\n')
    with progress_bar('x', quiet=True) as bar:
        assert bar is None

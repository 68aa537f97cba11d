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

"""Fixtures of the command-line tests: ``gear-hil`` run in this process."""

from gear_hil.cli.main import main
import pytest


@pytest.fixture
def cli(capsys):
    """Return a function running ``gear-hil ARGV...`` here: (exit code, stdout, stderr)."""
    def run(*argv):
        code = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err
    return run


@pytest.fixture
def one_line_error(cli):
    """Return a check: ``gear-hil ARGV`` exits 2, prints nothing, one error line with NEEDLE."""
    def check(argv, needle):
        code, out, err = cli(*argv)
        assert code == 2 and out == ''
        assert err.startswith('gear-hil: error: ') and err.count('\n') == 1, err
        assert needle in err, err
        assert 'Traceback' not in err
    return check

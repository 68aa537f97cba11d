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

import io
import json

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


#: The recording of the `simulated` fixture: 1.5 s of active gear, grade C.
RUN_ARGS = ['--duration', '1.5', '--settle', '0.5', '--mode', 'active', '--seed', '3',
            '--grade', 'C', '--quiet']


@pytest.fixture(scope='module')
def simulated(tmp_path_factory):
    """``simulate --json --out`` once per test module: (the recording, its JSON)."""
    path = tmp_path_factory.mktemp('analyze') / 'run.mcap'
    capture = pytest.MonkeyPatch()
    out = io.StringIO()
    capture.setattr('sys.stdout', out)
    try:
        assert main(['simulate', *RUN_ARGS, '--json', '--out', str(path)]) == 0
    finally:
        capture.undo()
    return path, json.loads(out.getvalue())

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

"""ament's linters as tests: flake8 (ament_flake8's own config), pep257, copyright headers."""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What the linters read: every Python file of the package, its tests and its build files.
SOURCES = ('gear_hil', 'gear_sim', 'gear_control', 'runway_gen', 'templates', 'test', 'setup.py')
#: The Apache-2.0 header every source file starts with (after a shebang line, if any), in
#: the form ament_copyright recognises.
HEADER = """\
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
"""


#: Files besides the Python ones that carry the header too: the build and CI scripts.
SCRIPTS = ('Makefile', '.ci/run')


def _python_files():
    for entry in SOURCES:
        path = ROOT / entry
        yield from ([path] if path.is_file() else sorted(path.rglob('*.py')))


@pytest.mark.lint
@pytest.mark.parametrize('linter', ['ament_copyright', 'ament_pep257'])
def test_aments_own_linter_passes_where_ros_has_it(linter):
    # package.xml declares these two, as ament_python packages do; they come with a ROS
    # install (colcon test), not on PyPI, where the checks above stand in for them.
    main = pytest.importorskip(f'{linter}.main', reason=f'{linter} is not on PyPI; it '
                               'runs under colcon test on a ROS install').main
    assert main(argv=[str(ROOT / s) for s in SOURCES]) == 0


@pytest.mark.lint
def test_flake8_with_ament_config():
    from ament_flake8.main import main_with_errors

    rc, errors = main_with_errors(argv=[str(ROOT / s) for s in SOURCES])
    assert rc == 0, f'{len(errors)} flake8 errors:\n' + '\n'.join(errors[:50])


@pytest.mark.lint
def test_docstrings_pass_ament_pep257():
    # ament_pep257's settings: the pep257 convention less its default ignores.
    ignore = 'D100,D101,D102,D103,D104,D105,D106,D107,D203,D212,D404'
    proc = subprocess.run([sys.executable, '-m', 'pydocstyle', '--convention=pep257',
                           f'--add-ignore={ignore}', *SOURCES],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_source_file_has_the_copyright_header():
    missing = []
    for path in [*_python_files(), *(ROOT / s for s in SCRIPTS)]:
        text = path.read_text(encoding='utf-8')
        if text.startswith('#!'):
            text = text.split('\n', 1)[1]
        if not text.startswith(HEADER):
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, f'no Apache-2.0 header: {missing}'
    assert 'Apache License' in (ROOT / 'LICENSE').read_text()

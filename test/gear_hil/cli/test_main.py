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

"""Tests of gear_hil.cli.main: the one registry of verbs, the dispatch and bad input (exit 2)."""

import ast
import importlib
from pathlib import Path
import pkgutil

import gear_hil.cli
from gear_hil.cli.main import build_parser, main, VERBS
import pytest

CLI_DIR = Path(gear_hil.cli.__file__).parent
#: The modules of gear_hil.cli that are not verbs.
NOT_VERBS = {'main', 'api'}


def test_every_verb_module_has_add_arguments_main_and_help():
    names = {m.name for m in pkgutil.iter_modules([str(CLI_DIR)])} - NOT_VERBS
    assert names == set(VERBS)  # every module of gear_hil.cli but main and api is a verb
    for name, verb in VERBS.items():
        assert verb is importlib.import_module(f'gear_hil.cli.{name}')
        assert callable(verb.add_arguments) and callable(verb.main), name
        assert isinstance(verb.HELP, str) and '\n' not in verb.HELP, name


def test_the_help_lists_the_verbs_in_the_registry_order():
    sub = next(a for a in build_parser()._actions if a.dest == 'command')
    assert list(sub.choices) == list(VERBS) == [
        'simulate', 'run', 'demo', 'bench', 'report', 'paper', 'tune', 'analyze', 'recover',
        'conformance', 'replay', 'param']


def _imported(path):
    """Return the modules that ``path`` imports (absolute names), anywhere in the file."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
            yield from (f'{node.module}.{a.name}' for a in node.names)


def test_the_registry_of_main_is_the_only_registration():
    # Only main builds subparsers; no module of the package imports it, and no module
    # below the CLI adds a verb or imports the CLI.
    for path in sorted(CLI_DIR.glob('*.py')):
        text = path.read_text(encoding='utf-8')
        if path.stem != 'main':
            assert 'gear_hil.cli.main' not in set(_imported(path)), path.name
            assert 'from . import' not in text and 'from .main' not in text, path.name
            assert 'add_subparsers' not in text and 'add_parser(' not in text, path.name
    for path in sorted(CLI_DIR.parent.rglob('*.py')):
        if path.parent != CLI_DIR:
            assert 'add_parser(' not in path.read_text(encoding='utf-8'), path
            assert not any(m.startswith('gear_hil.cli') for m in _imported(path)), path


def test_a_verb_is_dispatched_with_its_parsed_options(monkeypatch):
    seen = []
    monkeypatch.setattr(VERBS['tune'], 'main', lambda args: seen.append(args) or 7)
    assert main(['tune', '--gear', 'nose', '--json']) == 7
    assert seen[0].command == 'tune' and seen[0].gear == 'nose' and seen[0].json


def test_keyboard_interrupt_exits_130(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(VERBS['simulate'], 'main', interrupted)
    assert main(['simulate']) == 130
    assert capsys.readouterr().err == 'gear-hil: interrupted\n'


def test_a_verb_without_ros_exits_2_with_one_line_and_other_missing_modules_raise(
        monkeypatch, capsys):
    def needs(name):
        def verb(args):
            raise ModuleNotFoundError(f'No module named {name!r}', name=name)
        return verb

    monkeypatch.setattr(VERBS['replay'], 'main', needs('rclpy.qos'))
    assert main(['replay', 'x.mcap']) == 2
    assert capsys.readouterr().err == (
        'gear-hil: error: replay needs ROS 2 (rclpy and the message packages), and rclpy.qos '
        'is not installed: pip install "gear_hil[ros]", or source a ROS 2 Jazzy install\n')
    monkeypatch.setattr(VERBS['replay'], 'main', needs('numpy'))  # no ROS module: a bug
    with pytest.raises(ModuleNotFoundError, match='numpy'):
        main(['replay', 'x.mcap'])


@pytest.mark.parametrize('argv, needle', [
    (['simulate', '--grade', 'Z'], "--grade: invalid choice: 'Z'"),
    (['simulate', '--speed', '-1'], '--speed: must be > 0'),
    (['simulate', '--duration', '-2'], '--duration: must be > 0'),
    (['simulate', '--duration', 'abc'], "--duration: invalid float value: 'abc'"),
    (['simulate', '--dt', '0'], '--dt: must be >= 1e-06'),
    (['simulate', '--coherence', '1.5'], '--coherence: must be <= 1'),
    (['simulate', '--grade', 'custom'], '--sigma'),
    (['simulate', '--settle', '40'], '--settle: must be below duration_s'),
    (['simulate', '--params', '/nonexistent/p.yaml'], 'cannot read params file'),
    (['frobnicate'], 'invalid choice'),
    (['demo', '--seeds', '0'], '--seeds: must be >= 1'),
])
def test_bad_input_exits_2_with_one_line(cli, argv, needle):
    code, out, err = cli(*argv)
    assert code == 2 and out == ''
    assert err.count('\n') == 1 and err.startswith('gear-hil: error: ')
    assert needle in err


@pytest.mark.parametrize('text, needle', [
    ('airframe:\n  fuselage_mass_kg: -5.0\n', 'airframe.fuselage_mass_kg: must be > 0'),
    ('airframe:\n  nose:\n    tyre_stiffness_n_per_m: .nan\n',
     'airframe.nose.tyre_stiffness_n_per_m: must be finite'),
    ('actuator:\n  spool_limit_m: big\n', 'actuator.spool_limit_m: expected a number'),
    ('airframe: [1, 2\n', 'cannot parse params file'),
    ('- 1\n- 2\n', 'must hold a mapping'),
    ('engines: 2\n', 'unknown section'),
])
def test_bad_params_file_exits_2(cli, tmp_path, text, needle):
    f = tmp_path / 'bad.yaml'
    f.write_text(text)
    code, _, err = cli('simulate', '--params', str(f))
    assert code == 2 and err.count('\n') == 1 and needle in err


def test_console_script_has_no_traceback(gear_hil_cli):
    # The real entry point, in a subprocess: exit code 2 and a single line.
    proc = gear_hil_cli('simulate', '--speed', '-3', timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ['gear-hil: error: --speed: must be > 0, got -3.0']
    assert 'Traceback' not in proc.stderr


@pytest.mark.parametrize('argv, needle', [
    (['simulate', '--duration', '2', '--settle', '1.9996'], '--settle: leaves no step'),
    (['simulate', '--duration', '0.0004', '--settle', '0'], '--settle: leaves no step'),
    (['simulate', '--dt', '1e-300'], '--dt: must be >= 1e-06'),
])
def test_more_bad_input(cli, argv, needle):
    code, out, err = cli(*argv)
    assert code == 2 and err.count('\n') == 1 and needle in err


# --- The bad-input audit (issue 5, item 6): every subcommand, every kind of bad file. ------
# Each case: the file to create (name -> content, bytes or text), the command line (FILE is
# replaced by the file's path, GOOD by a valid recording, TMP by a fresh folder) and a text
# the one error line must hold. Required: exit 2, nothing on stdout, exactly one line on
# stderr starting 'gear-hil: error: ', no traceback.

_YAML = {
    'syntax': ('airframe: [1, 2\n', 'cannot parse params file'),
    'list': ('- 1\n- 2\n', 'must hold a mapping'),
    'scalar': ('42\n', 'must hold a mapping'),
    'section not a mapping': ('airframe: 5\n', 'airframe: expected a mapping'),
    'leaf a mapping': ('airframe:\n  fuselage_mass_kg:\n    a: 1\n',
                       'airframe.fuselage_mass_kg: expected a number'),
    'gear a list': ('controller:\n  nose: [1]\n', 'controller.nose: expected a mapping'),
    'string for a double': ('airframe:\n  fuselage_mass_kg: heavy\n',
                            'airframe.fuselage_mass_kg: expected a number'),
    'list for an int': ('runway:\n  seed: [1]\n', 'seed: expected an integer'),
    'bool for an int': ('runway:\n  seed: true\n', 'seed: expected an integer'),
    'int for a string': ('runway:\n  grade: 4\n', 'grade: expected a string'),
    'list for a string': ('controller:\n  nose:\n    anti_windup: [a]\n',
                          'anti_windup: expected a string'),
    'int beyond int64': ('runway:\n  seed: 99999999999999999999999\n',
                         'seed: must fit a 64-bit integer'),
    'double overflow': ('airframe:\n  fuselage_mass_kg: 1e400\n', 'must be finite'),
    'unknown key': ('airframe:\n  wings: 2\n', 'airframe.wings: unknown parameter'),
    'unknown section': ('engines: 2\n', 'unknown section'),
    'non-string key': ('1: 2\nfoo: 3\n', 'unknown section'),
    'duplicate key': ('airframe:\n  fuselage_mass_kg: 1.0\n  fuselage_mass_kg: 2.0\n',
                      "line 3: duplicate key 'fuselage_mass_kg'"),
    'tab indent': ('airframe:\n\tfuselage_mass_kg: 1\n', 'cannot parse params file'),
    'python tag': ('airframe: !!python/object/apply:os.system [ls]\n',
                   'cannot parse params file'),
    'NUL byte': ('airframe: "\x00"\n', 'cannot parse params file'),
    'binary junk': (bytes(range(256)) * 2, 'not UTF-8'),
    'nested too deeply': ('a: ' + '[' * 1500 + ']' * 1500 + '\n', 'nested too deeply'),
}


_CSV = {
    'missing column': ('distance_m\n0\n1\n', 'columns distance_m'),
    'non-numeric': ('distance_m,elevation_m\n0,0\n1,abc\n', 'line 3 column elevation_m: not a '
                    "number: 'abc'"),
    'empty': ('', 'is empty'),
    'header only': ('distance_m,elevation_m\n', '0 data row(s)'),
    'NaN': ('distance_m,elevation_m\n0,0\n1,nan\n', 'not finite'),
    'Inf': ('distance_m,elevation_m\n0,0\ninf,0\n', 'not finite'),
    'repeated distance': ('distance_m,elevation_m\n0,0\n0,0\n', 'strictly increasing'),
    'decreasing distance': ('distance_m,elevation_m\n1,0\n0,0\n', 'strictly increasing'),
    'no header': ('0,0\n1,0\n2,0\n', 'no header row'),
    'ragged row': ('distance_m,elevation_m\n0,0,1\n1,0\n', '3 field(s), expected 2'),
    'NUL byte': ('distance_m,elevation_m\n0,0\x00\n1,0\n', 'runway profile'),
    'binary junk': (bytes(range(128, 256)) * 3, 'not UTF-8'),
    'UTF-16': ('distance_m,elevation_m\n0,0\n1,0\n'.encode('utf-16'), 'not UTF-8'),
    'a directory': (None, 'cannot read runway profile'),
}


_MCAP = {
    'empty file': (b'', 'not an MCAP file'),
    'random bytes': (bytes(range(256)) * 16, 'not an MCAP file'),
    'magic only': (b'\x89MCAP0\r\n', 'unfinished'),
    'truncated': ('half', 'unfinished'),
    'a few bytes of a recording': ('head', 'unfinished'),
    'non-ROS MCAP': ('json', 'not a gear_hil recording'),
    'a directory': (None, 'bad.input'),
    'missing file': ('missing', 'bad.input'),
}


def _audit_cases():
    cases = []
    for name, (text, needle) in _YAML.items():
        cases.append((f'simulate params: {name}', text, ['simulate', '--params', 'FILE'],
                      needle))
    for name in ('syntax', 'string for a double', 'unknown key', 'duplicate key'):
        text, needle = _YAML[name]
        cases += [
            (f'demo params: {name}', text, ['demo', '--params', 'FILE'], needle),
            (f'run params: {name}', text, ['run', '--params', 'FILE', '--out', 'TMP/r.mcap'],
             needle),
            (f'paper params: {name}', text, ['paper', '--params', 'FILE', '--out', 'TMP/p.md',
                                             '--figures', 'TMP/fig'], needle),
        ]
    for name in ('syntax', 'list', 'string for a double', 'duplicate key', 'binary junk'):
        text, needle = _YAML[name]
        cases.append((f'tune params: {name}', text, ['tune', '--params', 'FILE'], needle))
    for name, (text, needle) in _CSV.items():
        cases.append((f'profile: {name}', text, ['simulate', '--profile', 'FILE',
                                                 '--duration', '2', '--settle', '1'], needle))
    cases.append(('run profile: non-numeric', _CSV['non-numeric'][0],
                  ['run', '--profile', 'FILE', '--out', 'TMP/r.mcap'], 'not a number'))
    for name, (content, needle) in _MCAP.items():
        cases += [
            (f'analyze: {name}', content, ['analyze', 'FILE'], needle),
            (f'bench --analysis: {name}', content, ['bench', '--analysis', 'FILE'], needle),
        ]
        if name == 'truncated':
            continue  # report reads a cut recording up to the cut, by design (issue 5 item 4)
        cases += [
            (f'report passive: {name}', content,
             ['report', '--passive', 'FILE', '--active', 'GOOD', '--out', 'TMP/rep'],
             'bad.input'),
            (f'report active: {name}', content,
             ['report', '--passive', 'GOOD', '--active', 'FILE', '--out', 'TMP/rep'],
             'bad.input'),
        ]
    cases += [
        ('run --domain-id too large', None, ['run', '--domain-id', '233', '--out', 'TMP/r.mcap'],
         '--domain-id: must be an integer in 0..232'),
        ('run --domain-id negative', None, ['run', '--domain-id', '-1', '--out', 'TMP/r.mcap'],
         '--domain-id: must be an integer in 0..232'),
        ('run --domain-id not a number', None, ['run', '--domain-id', 'x'],
         "--domain-id: invalid int value: 'x'"),
    ]
    return cases


@pytest.fixture(scope='module')
def good_recording(tmp_path_factory):
    """Return a short valid recording, written by ``simulate --out``."""
    path = tmp_path_factory.mktemp('good') / 'good.mcap'
    assert main(['simulate', '--duration', '1.5', '--settle', '0.5', '--quiet',
                 '--out', str(path)]) == 0
    return path


def _materialise(content, path, good):
    """Create the bad file at ``path`` from its case content."""
    from mcap.writer import Writer

    if content is None:
        path.mkdir()
    elif content == 'missing':
        pass
    elif content in ('half', 'head'):
        data = good.read_bytes()
        path.write_bytes(data[:len(data) // 2] if content == 'half' else data[:100])
    elif content == 'json':
        with open(path, 'wb') as stream:
            writer = Writer(stream)
            writer.start()
            schema = writer.register_schema(name='x', encoding='jsonschema', data=b'{}')
            channel = writer.register_channel(topic='/foo', message_encoding='json',
                                              schema_id=schema)
            writer.add_message(channel, log_time=0, publish_time=0, data=b'{"a": 1}')
            writer.finish()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding='utf-8')


@pytest.mark.parametrize('case', _audit_cases(), ids=lambda c: c[0])
def test_bad_input_audit(cli, tmp_path, good_recording, case):
    _, content, argv, needle = case
    bad = tmp_path / 'bad.input'
    _materialise(content, bad, good_recording)
    argv = [a.replace('FILE', str(bad)).replace('GOOD', str(good_recording))
            .replace('TMP', str(tmp_path)) for a in argv]
    before = sorted(p.name for p in tmp_path.iterdir())
    code, out, err = cli(*argv)
    assert code == 2, err
    assert out == '' and 'Traceback' not in err
    assert err.count('\n') == 1 and err.startswith('gear-hil: error: '), err
    assert needle in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing was written


@pytest.mark.parametrize('command', [
    ['simulate', '--duration', '1', '--settle', '0', '--out', 'EXISTING'],
    ['run', '--duration', '1', '--settle', '0', '--out', 'EXISTING'],
    ['report', '--passive', 'GOOD', '--active', 'GOOD', '--out', 'EXISTING'],
    ['paper', '--seeds', '1', '--out', 'EXISTING', '--figures', 'TMP/fig'],
], ids=lambda c: c[0])
def test_an_existing_file_is_never_clobbered(cli, tmp_path, good_recording, command):
    existing = tmp_path / 'precious.mcap'
    existing.write_bytes(b'\x89MCAP0\r\nprecious user data\n')
    before = existing.read_bytes()
    argv = [a.replace('EXISTING', str(existing)).replace('GOOD', str(good_recording))
            .replace('TMP', str(tmp_path)) for a in command]
    code, out, err = cli(*argv)
    assert code == 2 and out == '' and err.count('\n') == 1 and 'Traceback' not in err
    assert 'exist' in err
    assert existing.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['precious.mcap']


def test_the_command_runs_openblas_on_one_thread_as_the_nodes_do_unless_told():
    import os
    import subprocess
    import sys

    code = ('import os, sys; import gear_hil.cli.main; '
            'print(os.environ.get("OPENBLAS_NUM_THREADS"))')
    env = {k: v for k, v in os.environ.items() if k != 'OPENBLAS_NUM_THREADS'}
    got = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=60, check=True).stdout.split()
    assert got == ['1']
    env['OPENBLAS_NUM_THREADS'] = '2'  # a user's own setting stands
    got = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=60, check=True).stdout.split()
    assert got == ['2']

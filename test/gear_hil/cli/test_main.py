"""Tests of the gear-hil command line: JSON output, tables and bad input (exit 2)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gear_hil.cli.main import main


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_json_has_the_documented_keys(capsys):
    code, out, err = _run(capsys, 'simulate', '--duration', '3', '--settle', '1', '--json',
                          '--mode', 'passive', '--seed', '4')
    assert code == 0 and err == ''
    doc = json.loads(out)
    rms = doc['rms']
    for key in ('bounce_accel', 'pitch_accel', 'roll_accel', 'bounce_disp', 'pitch_disp',
                'roll_disp'):
        assert rms[key] > 0.0
    assert set(rms['strut_travel']) == {'nose', 'left_main', 'right_main'}
    cfg = doc['config']
    assert cfg['mode'] == 'passive' and cfg['runway']['seed'] == 4
    assert cfg['runway']['grade'] == 'D' and cfg['runway']['speed_m_per_s'] == 18.0
    assert cfg['settle_s'] == 1.0 and cfg['n_steps'] == 3000
    assert cfg['plant']['airframe']['fuselage_mass_kg'] == 22000.0
    assert doc['units']['bounce_accel'] == 'm/s^2'


def test_simulate_options_reach_the_config(capsys, tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('airframe:\n  fuselage_mass_kg: 25000.0\nactuator:\n  spool_limit_m: 0.002\n'
                 'controller:\n  nose:\n    gains:\n      kp: 0.2\n')
    code, out, _ = _run(capsys, 'simulate', '--duration', '2', '--settle', '0.5', '--json',
                        '--grade', 'custom', '--sigma', '0.01', '--alpha', '0.2',
                        '--speed', '5', '--dt', '0.002', '--tracks', 'delayed',
                        '--coherence', '0.5', '--params', str(f), '--quiet')
    assert code == 0
    cfg = json.loads(out)['config']
    assert cfg['runway'] == {'grade': 'custom', 'sigma_m': 0.01, 'alpha_rad_per_m': 0.2,
                             'speed_m_per_s': 5.0, 'tracks': 'delayed', 'coherence': 0.5,
                             'seed': 0}
    assert cfg['dt_s'] == 0.002 and cfg['n_steps'] == 1000
    assert cfg['plant']['airframe']['fuselage_mass_kg'] == 25000.0
    assert cfg['plant']['actuator']['spool_limit_m'] == 0.002
    assert cfg['controller']['nose']['gains']['kp'] == 0.2


def test_simulate_table_and_demo(capsys):
    code, out, _ = _run(capsys, 'simulate', '--duration', '2', '--settle', '1')
    assert code == 0 and 'bounce acceleration' in out and 'strut travel, left main' in out
    code, out, _ = _run(capsys, 'demo', '--duration', '2', '--settle', '1')
    assert code == 0
    assert 'passive' in out and 'reduction' in out and '0.8551' in out
    code, out, _ = _run(capsys, 'demo', '--duration', '2', '--settle', '1', '--seeds', '3')
    assert code == 0 and 'seeds 0..2 (mean +/- sd)' in out and '+/-' in out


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
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = _run(capsys, *argv)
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
def test_bad_params_file_exits_2(capsys, tmp_path, text, needle):
    f = tmp_path / 'bad.yaml'
    f.write_text(text)
    code, _, err = _run(capsys, 'simulate', '--params', str(f))
    assert code == 2 and err.count('\n') == 1 and needle in err


def test_console_script_has_no_traceback():
    # The real entry point, in a subprocess: exit code 2 and a single line.
    proc = subprocess.run([sys.executable, '-m', 'gear_hil.cli.main', 'simulate', '--speed', '-3'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ['gear-hil: error: --speed: must be > 0, got -3.0']
    assert 'Traceback' not in proc.stderr


def test_runway_section_of_params_is_used_and_flags_win(capsys, tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('runway:\n  seed: 7\n  tracks: delayed\n  grade: custom\n  sigma_m: 0.01\n')
    code, out, _ = _run(capsys, 'simulate', '--duration', '2', '--settle', '1', '--json',
                        '--params', str(f))
    assert code == 0
    rw = json.loads(out)['config']['runway']
    assert (rw['seed'], rw['tracks'], rw['grade'], rw['sigma_m']) == (7, 'delayed', 'custom', 0.01)
    code, out, _ = _run(capsys, 'simulate', '--duration', '2', '--settle', '1', '--json',
                        '--params', str(f), '--seed', '3')
    assert json.loads(out)['config']['runway']['seed'] == 3


@pytest.mark.parametrize('argv, needle', [
    (['simulate', '--duration', '2', '--settle', '1.9996'], '--settle: leaves no step'),
    (['simulate', '--duration', '0.0004', '--settle', '0'], '--settle: leaves no step'),
    (['simulate', '--dt', '1e-300'], '--dt: must be >= 1e-06'),
    (['bench', '--batch', '0'], '--batch: must be >= 1'),
    (['bench', '--steps', '0'], '--steps: must be >= 1'),
])
def test_more_bad_input(capsys, argv, needle):
    code, out, err = _run(capsys, *argv)
    assert code == 2 and err.count('\n') == 1 and needle in err


def test_diverging_active_run_and_odd_files_exit_2(capsys, tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('airframe:\n  nose:\n    strut_stiffness_n_per_m: 1.0e+300\n')
    code, _, err = _run(capsys, 'simulate', '--duration', '2', '--settle', '1', '--params', str(f))
    assert code == 2 and err.count('\n') == 1 and 'diverged' in err
    g = tmp_path / 'latin1.yaml'
    g.write_bytes(b'airframe:\n  # \xe9\n')
    code, _, err = _run(capsys, 'simulate', '--params', str(g))
    assert code == 2 and 'not UTF-8' in err
    h = tmp_path / 'delay.yaml'
    h.write_text('actuator:\n  transport_delay_s: 1.0e+12\n')
    code, _, err = _run(capsys, 'simulate', '--params', str(h))
    assert code == 2 and 'actuator.transport_delay_s: must be <= 1' in err


def test_simulate_a_bump_and_a_measured_profile(capsys, tmp_path):
    # A 5 cm bump 20 m ahead at 10 m/s: flat until the nose reaches it, then a response.
    code, out, _ = _run(capsys, 'simulate', '--bump', '0.05,2,20', '--speed', '10',
                        '--duration', '6', '--settle', '0', '--json', '--mode', 'passive')
    assert code == 0
    doc = json.loads(out)
    assert doc['config']['runway_source'] == {'bump': {'height_m': 0.05, 'length_m': 2.0,
                                                       'start_m': 20.0}}
    assert doc['rms']['bounce_accel'] > 0.0
    f = tmp_path / 'runway.csv'
    f.write_text('distance_m,elevation_m\n0,0\n30,0.01\n200,0\n')
    code, out, _ = _run(capsys, 'simulate', '--profile', str(f), '--speed', '5',
                        '--duration', '4', '--settle', '1', '--json')
    assert code == 0 and json.loads(out)['config']['runway_source'] == {'profile_csv': str(f)}
    g = tmp_path / 'short.csv'
    g.write_text('distance_m,elevation_m\n0,0\n3,0.01\n')
    code, _, err = _run(capsys, 'simulate', '--profile', str(g), '--duration', '4',
                        '--settle', '1')
    assert code == 2 and err.count('\n') == 1
    code, _, err = _run(capsys, 'simulate', '--bump', '0.05,2')
    assert code == 2 and '--bump: expected H,L,X0' in err


def test_bump_response_starts_when_the_nose_meets_the_bump():
    from gear_hil.base.params import from_mapping
    from gear_hil.sim.simulate import SimConfig, simulate
    from runway_gen import ProfileRunway, bump_profile

    cfg = from_mapping(SimConfig, {'mode': 'passive', 'duration_s': 4.0, 'settle_s': 0.0,
                                   'runway': {'speed_m_per_s': 10.0}})
    runway = ProfileRunway(bump_profile(0.05, 2.0, 20.0, end_m=100.0), 10.0, cfg.dt_s,
                           cfg.plant.airframe.wheelbase_m)
    sig = simulate(cfg, keep=True, runway=runway).signals
    t = np.arange(cfg.n_steps) * cfg.dt_s
    moving = np.abs(sig['nose_strut_m']) > 1e-9
    assert t[moving][0] == pytest.approx(2.0, abs=2e-3)   # the nose reaches x = 20 m at 2 s
    assert np.all(sig['bounce_m'][t < 1.99] == 0.0)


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
    'non-numeric': ('distance_m,elevation_m\n0,0\n1,abc\n', "line 3 column elevation_m: not a "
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
    """A short valid recording, written by ``simulate --out``."""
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
def test_bad_input_audit(capsys, tmp_path, good_recording, case):
    _, content, argv, needle = case
    bad = tmp_path / 'bad.input'
    _materialise(content, bad, good_recording)
    argv = [a.replace('FILE', str(bad)).replace('GOOD', str(good_recording))
            .replace('TMP', str(tmp_path)) for a in argv]
    before = sorted(p.name for p in tmp_path.iterdir())
    code, out, err = _run(capsys, *argv)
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
def test_an_existing_file_is_never_clobbered(capsys, tmp_path, good_recording, command):
    existing = tmp_path / 'precious.mcap'
    existing.write_bytes(b'\x89MCAP0\r\nprecious user data\n')
    before = existing.read_bytes()
    argv = [a.replace('EXISTING', str(existing)).replace('GOOD', str(good_recording))
            .replace('TMP', str(tmp_path)) for a in command]
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == '' and err.count('\n') == 1 and 'Traceback' not in err
    assert 'exist' in err
    assert existing.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['precious.mcap']

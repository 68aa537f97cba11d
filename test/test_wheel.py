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

"""``pip install .`` alone gives a working offline ``gear-hil``, in a venv without ROS 2.

The package's wheel is built from the tracked files, installed with the dependencies pip
resolves from setup.py's install_requires (held at requirements.txt's tested versions, so
the pip cache serves them) into a fresh venv, and its ``gear-hil`` simulates, analyses a
recording, and says in one line that writing one needs ROS 2.
"""

import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.lint  # a whole-tree check: builds and installs the package


def _tracked_files():
    out = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard'],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [p for p in out.splitlines() if (ROOT / p).is_file()]


def _constraints(path: Path) -> Path:
    """Write requirements.txt's pins as pip constraints (which take no extras)."""
    lines = [ln.split('#')[0].strip() for ln in (ROOT / 'requirements.txt').read_text()
             .splitlines()]
    pins = [ln.split('==')[0].split('[')[0] + '==' + ln.split('==')[1] for ln in lines if ln]
    path.write_text('\n'.join(pins) + '\n')
    return path


def _venv(tmp):
    """Return the bin folder of a fresh venv with the wheel and its dependencies only."""
    src = tmp / 'src'
    for rel in _tracked_files():
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, src / rel)
    env = {k: v for k, v in os.environ.items()
           if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'VIRTUAL_ENV')}
    pip = [sys.executable, '-m', 'pip', '--disable-pip-version-check']
    subprocess.run([*pip, 'wheel', '--no-deps', '--quiet', '--wheel-dir', str(tmp / 'dist'),
                    str(src)], env=env, check=True, capture_output=True, timeout=300)
    wheel, = (tmp / 'dist').glob('gear_hil-*.whl')
    subprocess.run([sys.executable, '-m', 'venv', '--without-pip', str(tmp / 'venv')],
                   env=env, check=True, capture_output=True, timeout=120)
    python = tmp / 'venv' / 'bin' / 'python'
    # --no-compile: each module is compiled when first imported, not every one of scipy's
    proc = subprocess.run([*pip, '--python', str(python), 'install', '--quiet', '--no-compile',
                           '--constraint', str(_constraints(tmp / 'constraints.txt')),
                           str(wheel)], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return tmp / 'venv' / 'bin', env


def _run(venv, *args, cwd):
    bindir, env = venv
    return subprocess.run([str(bindir / 'gear-hil'), *args], cwd=cwd, capture_output=True,
                          text=True, env={**env, 'PATH': f'{bindir}:/usr/bin:/bin'},
                          timeout=120)


def test_pip_install_gives_a_working_offline_gear_hil(tmp_path):
    # One test, one venv (the build and install take most of its time): xdist gives a
    # module's tests to both workers, each of which would build its own.
    venv = _venv(tmp_path / 'wheel')
    _the_venv_has_no_ros_and_the_package_files(venv)
    _simulate_runs_and_gives_the_source_trees_numbers(venv, tmp_path)
    _analyze_reads_a_recording_and_out_says_it_needs_ros(venv, tmp_path)


def _the_venv_has_no_ros_and_the_package_files(venv):
    bindir, env = venv
    proc = subprocess.run([str(bindir / 'python'), '-c', 'import rclpy'], env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "No module named 'rclpy'" in proc.stderr
    share = bindir.parent / 'share' / 'gear_hil'
    assert (share / 'package.xml').is_file()
    assert (share / 'launch' / 'gear_hil.launch.py').is_file()
    assert (share / 'config' / 'gear_hil.yaml').is_file()
    assert {p.name for p in (share / 'config' / 'layouts').iterdir()} == {
        'gear_hil.foxglove.json', 'gear_hil.plotjuggler.xml'}


def _simulate_runs_and_gives_the_source_trees_numbers(venv, tmp_path):
    from gear_hil.base.params import from_mapping
    from gear_hil.sim.simulate import SimConfig, simulate

    proc = _run(venv, 'simulate', '--grade', 'D', '--speed', '18', '--duration', '1',
                '--settle', '0.2', '--dt', '0.002', '--json', '--quiet', cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    config = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 0.002, 'duration_s': 1.0,
                                      'settle_s': 0.2,
                                      'runway': {'grade': 'D', 'speed_m_per_s': 18.0}})
    assert doc['config']['n_steps'] == config.n_steps == 500
    want = simulate(config).rms()
    assert doc['rms'].keys() == want.keys()
    for key, value in want.items():
        assert doc['rms'][key] == pytest.approx(value, rel=1e-9), key
    assert doc['rms']['bounce_accel'] > 0


def _analyze_reads_a_recording_and_out_says_it_needs_ros(venv, tmp_path):
    from gear_hil.cli.main import main

    rec = tmp_path / 'run.mcap'
    assert main(['simulate', '--duration', '1', '--settle', '0.2', '--dt', '0.002', '--quiet',
                 '--out', str(rec)]) == 0  # written here, where ROS 2 is installed
    proc = _run(venv, 'analyze', str(rec), '--settle', '0.2', cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert 'ISO 2631-1' in proc.stdout and 'bounce_accel' in proc.stdout
    proc = _run(venv, 'simulate', '--duration', '1', '--settle', '0.2', '--out',
                str(tmp_path / 'new.mcap'), cwd=tmp_path)
    assert proc.returncode == 2 and not (tmp_path / 'new.mcap').exists()
    assert proc.stderr.splitlines() == [
        'gear-hil: error: --out: a recording needs ROS 2 (rclpy and the message packages), '
        'and builtin_interfaces is not installed: pip install "gear_hil[ros]", or source a '
        'ROS 2 Jazzy install']
    proc = _run(venv, 'run', '--duration', '1', '--settle', '0.2', cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1, proc.stderr
    assert 'run needs ROS 2' in proc.stderr and 'rclpy is not installed' in proc.stderr

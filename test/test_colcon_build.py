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

"""The package builds with colcon as an ament_python package, and its executables run."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.lint  # a whole-tree check: builds the package

NODES = ('runway_node', 'plant_node', 'pid_node', 'central_controller_node', 'recorder_node',
         'fault_node')


def _tracked_files():
    out = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard'],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [p for p in out.splitlines() if (ROOT / p).is_file()]


def test_colcon_build_installs_an_ament_python_package(tmp_path):
    src = tmp_path / 'src' / 'gear_hil'
    for rel in _tracked_files():
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, src / rel)
    # The rig bridge template, copied beside it as a rig engineer would (README.md there);
    # colcon does not look into a package's subfolders, so only this copy is built.
    shutil.copytree(ROOT / 'templates' / 'gear_bridge', tmp_path / 'src' / 'gear_bridge',
                    ignore=shutil.ignore_patterns('__pycache__'))
    bindir = str(Path(sys.executable).parent)
    env = {'PATH': f'{bindir}:/usr/bin:/bin', 'HOME': str(tmp_path)}
    proc = subprocess.run([str(Path(bindir) / 'colcon'), '--log-base', 'log', 'build',
                           '--base-paths', 'src', '--build-base', 'build',
                           '--install-base', 'install'],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    inst = tmp_path / 'install' / 'gear_hil'
    assert (inst / 'share/ament_index/resource_index/packages/gear_hil').is_file()
    assert (inst / 'share/gear_hil/package.xml').is_file()
    assert (inst / 'share/gear_hil/config/gear_hil.yaml').is_file()
    assert (inst / 'share/gear_hil/config/emulator.yaml').is_file()  # the emulator's params
    assert (inst / 'share/gear_hil/launch/gear_hil.launch.py').is_file()  # ros2 launch
    for exe in NODES + ('gear-hil',):
        path = inst / 'lib' / 'gear_hil' / exe
        assert path.is_file() and path.stat().st_mode & 0o111, exe
    # The installed pid_node runs (from the install tree) and rejects a bad gear cleanly.
    site = next((inst / 'lib').glob('python3*/site-packages'))
    # The paper page's template and phrases are package data (setup.py package_data).
    assert (site / 'gear_hil/analysis/templates/results.md.tmpl').is_file()
    assert (site / 'gear_hil/analysis/templates/results_phrases.tmpl').is_file()
    run = subprocess.run([str(inst / 'lib/gear_hil/pid_node'), '--ros-args', '-p', 'gear:=tail'],
                         env={**env, 'PYTHONPATH': str(site),
                              'ROS_DOMAIN_ID': os.environ['ROS_DOMAIN_ID'],
                              'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'},
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert "gear: must be one of nose, left_main, right_main, got 'tail'" in run.stderr
    assert 'Traceback' not in run.stderr
    # The template builds against it (package.xml: exec_depend gear_hil) and its node runs.
    bridge = tmp_path / 'install' / 'gear_bridge'
    assert (bridge / 'share/gear_bridge/config/bridge.yaml').is_file()
    bridge_site = next((bridge / 'lib').glob('python3*/site-packages'))
    run = subprocess.run([str(bridge / 'lib/gear_bridge/bridge'), '--ros-args', '-p',
                          'dt_s:=0.0'],
                         env={**env, 'PYTHONPATH': f'{bridge_site}:{site}',
                              'ROS_DOMAIN_ID': os.environ['ROS_DOMAIN_ID'],
                              'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'},
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and 'dt_s' in run.stderr and 'Traceback' not in run.stderr

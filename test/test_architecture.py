"""Architecture and packaging rules: pure cores, ament_python layout."""

import ast
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORES = ['gear_sim', 'gear_control', 'runway_gen']
FORBIDDEN = ('rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'rosgraph_msgs',
             'diagnostic_msgs', 'builtin_interfaces', 'rosidl_runtime_py')
#: Thin rclpy shells and the contract module: the only files allowed to import ROS.
SHELLS = {'gear_sim/node.py', 'gear_control/node.py', 'runway_gen/node.py',
          'gear_hil/contract/messages.py', 'gear_hil/nodes/runner.py', 'gear_hil/contract/ros_params.py',
          'gear_hil/nodes/recorder.py', 'gear_hil/nodes/export.py', 'gear_hil/nodes/pingpong.py',
          'gear_hil/nodes/conformance.py', 'gear_hil/nodes/replay.py',
          'gear_hil/nodes/fault.py', 'gear_hil/nodes/supervisor.py', 'gear_hil/nodes/peers.py'}


def _imports(path):
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name.split('.')[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split('.')[0]


@pytest.mark.parametrize('core', CORES + ['gear_hil'])
def test_cores_import_no_ros(core):
    for path in sorted((ROOT / core).rglob('*.py')):
        if str(path.relative_to(ROOT)) in SHELLS:
            continue
        bad = set(_imports(path)) & set(FORBIDDEN)
        assert not bad, f'{path.relative_to(ROOT)} imports {sorted(bad)}'


def test_importing_the_cores_and_simulator_loads_no_ros():
    code = ('import sys, gear_sim, gear_control, runway_gen, gear_hil.sim.simulate, gear_hil.cli.main, '
            'gear_hil.sim.theory, gear_hil.sim.stability; '
            f'bad = [m for m in sys.modules if m.split(".")[0] in {FORBIDDEN!r}]; '
            'print(bad); sys.exit(1 if bad else 0)')
    proc = subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr


#: gear_hil modules that run or time things (launchers, benchmarks, commands): besides the
#: shells, the only ones allowed to read the clock.
CLOCKED = {'gear_hil/stack/run.py', 'gear_hil/cli/bench.py', 'gear_hil/cli/analyze.py',
           'gear_hil/stack/conformance_run.py'}


def test_cores_read_no_clock():
    for core in CORES + ['gear_hil']:
        for path in (ROOT / core).rglob('*.py'):
            if str(path.relative_to(ROOT)) in SHELLS | CLOCKED:
                continue  # a node shell may time its own loop
            text = path.read_text(encoding='utf-8')
            for needle in ('time.time(', 'time.monotonic(', 'perf_counter(', 'datetime.now('):
                assert needle not in text, f'{path.relative_to(ROOT)} reads the clock'


def test_package_xml_is_format_3_with_the_ros_dependencies():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    assert root.findtext('name') == 'gear_hil'
    deps = {e.text for e in root if e.tag.endswith('depend')}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'rosgraph_msgs',
            'diagnostic_msgs'} <= deps
    assert root.find('export/build_type').text == 'ament_python'


def test_ament_python_layout():
    assert (ROOT / 'resource' / 'gear_hil').is_file()
    cfg = (ROOT / 'setup.cfg').read_text()
    assert 'script_dir=$base/lib/gear_hil' in cfg and 'install_scripts=$base/lib/gear_hil' in cfg
    setup = (ROOT / 'setup.py').read_text()
    assert "'share/ament_index/resource_index/packages'" in setup
    assert "'package.xml'" in setup
    for pkg in CORES + ['gear_hil']:
        assert (ROOT / pkg / '__init__.py').is_file()
        assert (ROOT / pkg / 'errors.py').is_file()
    assert (ROOT / 'bags' / '.gitignore').is_file()


def test_tests_mirror_the_source_tree():
    for pkg in CORES + ['gear_hil']:
        for mod in (ROOT / pkg).glob('*.py'):
            if mod.name in ('__init__.py', 'errors.py', 'paper.py', 'bench.py'):
                continue
            assert (ROOT / 'test' / pkg / f'test_{mod.name}').is_file(), f'no test for {pkg}/{mod.name}'


def test_requirements_are_pinned():
    lines = [ln.split('#')[0].strip() for ln in (ROOT / 'requirements.txt').read_text().splitlines()]
    reqs = [ln for ln in lines if ln]
    assert reqs and all('==' in r for r in reqs)
    names = {r.split('==')[0].split('[')[0].lower() for r in reqs}
    assert {'ros-jazzy-rclpy', 'ros-jazzy-common-interfaces', 'numpy', 'scipy', 'mcap',
            'mcap-ros2-support', 'matplotlib', 'rosbags'} <= names


def test_shipped_config_is_the_defaults_with_float_literals():
    from gear_control import ControllerParams
    from gear_hil.base.params import from_mapping, load_yaml
    from gear_sim import PlantParams

    data = load_yaml(ROOT / 'config' / 'gear_hil.yaml')
    assert from_mapping(PlantParams, {k: data[k] for k in ('airframe', 'actuator')}) == PlantParams()
    assert from_mapping(ControllerParams, data['controller']) == ControllerParams()

    def floats_are_floats(node, spec):
        for key, value in node.items():
            if isinstance(value, dict):
                floats_are_floats(value, getattr(spec, key))
            elif isinstance(getattr(spec, key), float):
                assert isinstance(value, float), f'{key}: write {value}.0 for a double'

    floats_are_floats({k: data[k] for k in ('airframe', 'actuator')}, PlantParams())
    floats_are_floats(data['controller'], ControllerParams())


def test_shipped_node_params_file_is_the_defaults():
    from gear_hil.base.params import load_yaml
    from gear_hil.stack.run import node_parameters
    from gear_hil.sim.simulate import SimConfig

    shipped = load_yaml(ROOT / 'config' / 'nodes.yaml')
    expected = node_parameters(SimConfig(), False, Path('bags/recording.mcap'), {})
    expected['recorder_node']['ros__parameters'].pop('run_config_json')
    assert shipped == expected


def test_docstrings_pass_ament_pep257():
    # ament_pep257's settings: the pep257 convention less its default ignores.
    ignore = 'D100,D101,D102,D103,D104,D105,D106,D107,D203,D212,D404'
    proc = subprocess.run([sys.executable, '-m', 'pydocstyle', '--convention=pep257',
                           f'--add-ignore={ignore}', *CORES, 'gear_hil', 'test'],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr

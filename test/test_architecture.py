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

"""Architecture and packaging rules: the layers, no cycles, pure cores, ament_python layout.

The layer order is written once, in .importlinter; docs/architecture.md draws it.
"""

import ast
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORES = ('gear_sim', 'gear_control', 'runway_gen')
PACKAGES = ('gear_hil', *CORES)
ROS = ('rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'rosgraph_msgs',
       'diagnostic_msgs', 'builtin_interfaces', 'rosidl_runtime_py', 'rcl_interfaces')
#: The folders whose modules may import ROS; elsewhere only a core's node.py (its shell) may.
ROS_FOLDERS = ('gear_hil/nodes', 'gear_hil/contract')
#: The folders whose modules may read the clock (they run or time things); elsewhere only a
#: core's node.py may. Cores, simulator, bags and analysis are functions of their inputs.
CLOCK_FOLDERS = ('gear_hil/nodes', 'gear_hil/stack', 'gear_hil/cli')
SHELL = 'node.py'
#: The thin rclpy shells and how long they may be (lines).
SHELL_LINES = 150


def _modules():
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob('*.py')):
            yield path, path.relative_to(ROOT)


def _in(rel: Path, folders) -> bool:
    return any(rel.parent == Path(f) or Path(f) in rel.parents for f in folders)


def _may(rel: Path, folders) -> bool:
    """Whether ``rel`` is in one of ``folders`` or is a core's node shell."""
    return _in(rel, folders) or (rel.parts[0] in CORES and rel.name == SHELL)


def _imports(path):
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name.split('.')[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split('.')[0]


def test_layers_hold_and_no_package_has_a_cycle():
    lint = Path(sys.executable).with_name('lint-imports')
    proc = subprocess.run([str(lint), '--config', str(ROOT / '.importlinter'), '--no-cache'],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-6000:] + proc.stderr[-2000:]
    assert 'broken' not in proc.stdout.lower().split('contracts:')[-1].split('kept')[0]


def test_no_import_cycle_between_any_two_modules():
    import grimp

    graph = grimp.build_graph(*PACKAGES, cache_dir=None)  # no cache folder in the tree
    ours = sorted(m for m in graph.modules if m.split('.')[0] in PACKAGES)
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(m):  # Tarjan's strongly connected components, iterative
        work = [(m, iter(sorted(graph.find_modules_directly_imported_by(m))))]
        index[m] = low[m] = len(index)
        stack.append(m)
        on_stack.add(m)
        while work:
            v, children = work[-1]
            for w in children:
                if w.split('.')[0] not in PACKAGES:
                    continue
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.find_modules_directly_imported_by(w)))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    scc = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        scc.append(w)
                        if w == v:
                            break
                    if len(scc) > 1:
                        cycles.append(sorted(scc))

    for m in ours:
        if m not in index:
            visit(m)
    # A package imports its own modules in __init__ (gear_sim, runway_gen): that is no cycle
    # unless a module imports its package back.
    assert not cycles, cycles


def test_ros_only_in_the_nodes_and_contract_folders_and_the_core_shells():
    for path, rel in _modules():
        if _may(rel, ROS_FOLDERS):
            continue
        bad = set(_imports(path)) & set(ROS)
        assert not bad, f'{rel} imports {sorted(bad)} (ROS belongs in {ROS_FOLDERS} or node.py)'


def test_importing_the_pure_layers_loads_no_ros():
    pure = ['gear_sim', 'gear_control', 'runway_gen', 'gear_hil.cli.main',
            'gear_hil.contract.topics', 'gear_hil.contract.node_params']
    for folder in ('base', 'sim', 'bag', 'analysis', 'stack', 'cli'):
        modules = sorted((ROOT / 'gear_hil' / folder).glob('*.py'))
        pure += [f'gear_hil.{folder}.{p.stem}' for p in modules if p.stem != '__init__']
    code = (f'import importlib, sys; [importlib.import_module(m) for m in {pure!r}]; '
            f'bad = sorted(m for m in sys.modules if m.split(".")[0] in {ROS!r}); '
            'print(bad); sys.exit(1 if bad else 0)')
    proc = subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_a_node_that_needs_no_filter_loads_no_scipy_signal():
    """Nodes import the cores' parameter modules; the packages load the rest on first use.

    scipy.signal took 1.2 s of a node's 2.5 s start (python -X importtime), and a restarted
    process loads under the real-time stack's load (docs/faults.md).
    """
    nodes = ['gear_control.node', 'gear_hil.nodes.recorder', 'gear_hil.nodes.fault',
             'gear_hil.nodes.supervisor']
    code = (f'import importlib, sys; [importlib.import_module(m) for m in {nodes!r}]; '
            'print(sorted(m for m in ("scipy.signal", "scipy.stats") if m in sys.modules))')
    proc = subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == '[]', proc.stdout + proc.stderr


@pytest.mark.parametrize('package', ['gear_sim', 'runway_gen'])
def test_a_lazy_package_gives_every_name_it_lists(package):
    import importlib
    import pkgutil

    module = importlib.import_module(package)
    submodules = [importlib.import_module(f'{package}.{m.name}')
                  for m in pkgutil.iter_modules(module.__path__) if m.name != 'node']
    for name in module.__all__:  # each name is the object one of its modules defines
        value = getattr(module, name)
        assert any(getattr(m, name, None) is value for m in submodules), name
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError, match=f"module '{package}' has no attribute 'nope'"):
        module.nope


def test_only_nodes_stack_and_cli_read_the_clock():
    for path, rel in _modules():
        if _may(rel, CLOCK_FOLDERS):
            continue
        text = path.read_text(encoding='utf-8')
        for needle in ('time.time(', 'time.monotonic(', 'perf_counter(', 'datetime.now(',
                       'time.time_ns(', 'time.monotonic_ns(', 'perf_counter_ns('):
            assert needle not in text, f'{rel} reads the clock ({needle})'


def test_node_shells_are_thin():
    shells = [ROOT / core / SHELL for core in CORES]
    shells += [p for p in sorted((ROOT / 'gear_hil' / 'nodes').glob('*.py'))
               if 'def main(' in p.read_text(encoding='utf-8')
               and '(Node)' in p.read_text(encoding='utf-8')]
    long = {str(p.relative_to(ROOT)): n for p in shells
            if (n := _lines_below_the_licence(p)) > SHELL_LINES}
    assert not long, f'node shells over {SHELL_LINES} lines (below the licence): {long}'


def _lines_below_the_licence(path: Path) -> int:
    """Count the lines of ``path`` after its leading comment block (the licence header)."""
    lines = path.read_text(encoding='utf-8').splitlines()
    top = next((i for i, line in enumerate(lines) if not line.startswith('#')), len(lines))
    return len(lines) - top


def test_the_shell_line_count_skips_only_the_licence(tmp_path):
    shell = tmp_path / 'shell.py'
    shell.write_text('# Copyright\n#\n# Licence\n\n"""Doc."""\n# a comment\nx = 1\n')
    assert _lines_below_the_licence(shell) == 4


def test_tests_mirror_the_source_tree():
    # Every module has test/<its folder>/test_<module>.py, and every such test names a module.
    missing = []
    for path, rel in _modules():
        if path.name in ('__init__.py', 'errors.py'):
            continue
        test = ROOT / 'test' / rel.parent / f'test_{path.name}'
        if not test.is_file():
            missing.append(str(rel))
    assert not missing, f'no test for {missing}'
    orphans = []
    for test in sorted((ROOT / 'test').rglob('test_*.py')):
        rel = test.relative_to(ROOT / 'test')
        if len(rel.parts) == 1:
            continue  # repository-wide rules: test_architecture, test_lint, test_colcon_build
        if not (ROOT / rel.parent / test.name.removeprefix('test_')).is_file():
            orphans.append(str(rel))
    assert not orphans, f'tests without a module: {orphans}'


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
    for pkg in PACKAGES:
        assert (ROOT / pkg / '__init__.py').is_file()
    for pkg in (*CORES, 'gear_hil/base'):
        assert (ROOT / pkg / 'errors.py').is_file()
    for folder in sorted(p for p in (ROOT / 'gear_hil').iterdir() if p.is_dir()
                         and p.name != '__pycache__'):
        assert (folder / '__init__.py').is_file(), f'{folder.name} is no package'
    assert (ROOT / 'bags' / '.gitignore').is_file()


def test_console_scripts_point_at_modules_with_main():
    import importlib

    setup = (ROOT / 'setup.py').read_text()
    tree = ast.parse(setup)
    scripts = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
               and isinstance(n.value, str) and ' = ' in n.value and ':' in n.value]
    assert len(scripts) >= 6, scripts
    for entry in scripts:
        name, target = (s.strip() for s in entry.split('='))
        module, func = target.split(':')
        assert (ROOT / (module.replace('.', '/') + '.py')).is_file(), entry
        if name == 'gear-hil':
            assert callable(getattr(importlib.import_module(module), func))


def test_requirements_are_pinned():
    text = (ROOT / 'requirements.txt').read_text()
    lines = [ln.split('#')[0].strip() for ln in text.splitlines()]
    reqs = [ln for ln in lines if ln]
    assert reqs and all('==' in r for r in reqs)
    names = {r.split('==')[0].split('[')[0].lower() for r in reqs}
    assert {'ros-jazzy-rclpy', 'ros-jazzy-common-interfaces', 'numpy', 'scipy', 'mcap',
            'mcap-ros2-support', 'matplotlib', 'rosbags', 'import-linter',
            'ros-jazzy-ament-flake8'} <= names


def _floats_are_floats(node, spec):
    # A YAML double written 1.0, not 1 (generate_parameter_library's convention).
    for key, value in node.items():
        if isinstance(value, dict):
            _floats_are_floats(value, getattr(spec, key))
        elif isinstance(getattr(spec, key), float):
            assert isinstance(value, float), f'{key}: write {value}.0 for a double'


def test_shipped_config_is_the_defaults_with_float_literals():
    from gear_control import ControllerParams
    from gear_hil.base.params import from_mapping, load_yaml
    from gear_sim import PlantParams

    data = load_yaml(ROOT / 'config' / 'gear_hil.yaml')
    plant = {k: data[k] for k in ('airframe', 'actuator')}
    assert from_mapping(PlantParams, plant) == PlantParams()
    assert from_mapping(ControllerParams, data['controller']) == ControllerParams()

    _floats_are_floats({k: data[k] for k in ('airframe', 'actuator')}, PlantParams())
    _floats_are_floats(data['controller'], ControllerParams())


@pytest.mark.parametrize('name', ['skyhook', 'compensated-skyhook', 'lqr'])
def test_shipped_controller_params_are_the_defaults_with_float_literals(name):
    from gear_control.laws import load_law
    from gear_hil.base.params import load_yaml

    spec = load_law(name)
    data = load_yaml(ROOT / 'config' / 'controllers' / f'{name}.yaml')
    assert data == spec.params().to_dict()  # every parameter, each its default

    _floats_are_floats(data, spec.params())


def test_the_shipped_no_imu_form_of_compensated_skyhook_needs_no_imu():
    from gear_control.laws import load_law
    from gear_hil.base.params import load_yaml

    spec = load_law('compensated-skyhook')
    data = load_yaml(ROOT / 'config' / 'controllers' / 'compensated-skyhook-no-imu.yaml')
    params = spec.params(data)
    assert not spec.needs_imu(params, 0.001)
    assert params.left_main.replace(skyhook_damping_n_s_per_m=20000.0) == \
        spec.params().left_main  # the rest is the defaults


def test_shipped_node_params_file_is_the_defaults():
    from gear_hil.base.params import load_yaml
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.run import node_parameters

    shipped = load_yaml(ROOT / 'config' / 'nodes.yaml')
    expected = node_parameters(SimConfig(), False, Path('bags/recording.mcap'), {})
    expected['recorder_node']['ros__parameters'].pop('run_config_json')
    assert shipped == expected


@pytest.mark.parametrize('pattern', ['from gear_hil import *', 'import *'])
def test_no_star_imports(pattern):
    for path, rel in _modules():
        assert pattern not in path.read_text(encoding='utf-8'), rel


def test_the_architecture_map_names_every_module_in_its_layer():
    rows = {line.split('`')[1]: line for line in
            (ROOT / 'docs' / 'architecture.md').read_text().splitlines()
            if line.startswith('| `gear_hil/')}
    unnamed = []
    for layer in sorted(p for p in (ROOT / 'gear_hil').iterdir() if (p / '__init__.py').exists()):
        row = rows.get(f'gear_hil/{layer.name}', '')
        assert row, f'docs/architecture.md has no row for gear_hil/{layer.name}'
        for module in sorted(layer.glob('*.py')):
            text = module.read_text()
            verb = layer.name == 'cli' and '\ndef add_arguments(' in text  # "a module per verb"
            if module.stem not in ('__init__', 'main') and not verb \
                    and f'`{module.stem}`' not in row:
                unnamed.append(f'{layer.name}/{module.name}')
    assert not unnamed, f'docs/architecture.md does not name {unnamed}'

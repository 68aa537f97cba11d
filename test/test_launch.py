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

"""launch/gear_hil.launch.py starts what ``gear-hil run`` starts for the same options.

Its table (gear_hil.stack.run.stack_nodes of gear_hil.cli.run.plan_of) is checked against
the processes of a DistributedRun built (not started) from the same ``gear-hil run``
options, everywhere; the launch description itself is loaded with launch_ros where that
can be imported (it is no PyPI wheel: a ROS 2 install has it).
"""

import ast
import importlib.util
from pathlib import Path
import shutil

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / 'launch' / 'gear_hil.launch.py'

#: Launch arguments -> the same ``gear-hil run`` options.
CASES = [
    ({'duration': '1', 'settle': '0.2'}, ['--duration', '1', '--settle', '0.2']),
    ({'grade': 'B', 'speed': '5', 'mode': 'passive', 'duration': '2', 'settle': '1'},
     ['--grade', 'B', '--speed', '5', '--mode', 'passive', '--duration', '2', '--settle', '1']),
    ({'controller': 'lqr', 'realtime': 'true', 'rate': '500', 'duration': '1', 'settle': '0.2'},
     ['--controller', 'lqr', '--realtime', '--rate', '500', '--duration', '1', '--settle',
      '0.2']),
    ({'controller': 'compensated-skyhook', 'duration': '1', 'settle': '0.2',
      'params_file': str(ROOT / 'config' / 'gear_hil.yaml')},
     ['--controller', 'compensated-skyhook', '--duration', '1', '--settle', '0.2', '--params',
      str(ROOT / 'config' / 'gear_hil.yaml')]),
]


@pytest.fixture(scope='module')
def launch_file():
    spec = importlib.util.spec_from_file_location('gear_hil_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # needs no launch: it imports launch where it uses it
    return module


def _gear_hil_run(argv):
    """Return the processes of ``gear-hil run ARGV`` (a DistributedRun built, not started)."""
    from gear_hil.cli.main import build_parser
    from gear_hil.cli.run import run_setup
    from gear_hil.stack.run import DistributedRun

    setup, _ = run_setup(build_parser().parse_args(['run', *argv]))
    run = DistributedRun(**setup)
    shutil.rmtree(run.log_dir)
    return run


@pytest.mark.parametrize('values, argv', CASES)
def test_the_launch_table_is_what_gear_hil_run_starts(launch_file, tmp_path, values, argv):
    out = str(tmp_path / 'run.mcap')
    plan, table = launch_file.node_table({**values, 'out': out})
    shutil.rmtree(plan.log_dir)
    run = _gear_hil_run([*argv, '--out', out])
    assert [n.name for n in table] == list(run.nodes) == run.order  # what it starts, in order
    assert table == list(run.nodes.values())
    for node in table:  # and gear-hil run starts each as that module with those arguments
        cmd = run.command(node.name)
        assert cmd[1:3] == ['-m', node.module] and cmd[-len(node.ros_args()):] == node.ros_args()
    controllers = {n.executable for n in table} - {'runway_node', 'plant_node', 'recorder_node'}
    assert controllers == ({'central_controller_node'} if 'lqr' in argv else {'pid_node'})
    plant = table[-1].parameters
    assert plant['realtime'] == ('--realtime' in argv)
    assert plant['dt_s'] == (0.002 if '500' in argv else 0.001)
    assert table[0].parameters['output_path'] == out


def test_every_executable_is_a_console_script_and_the_launch_file_is_installed():
    from gear_hil.stack.run import EXECUTABLES

    setup = (ROOT / 'setup.py').read_text()
    scripts = {n.value.split('=')[0].strip() for n in ast.walk(ast.parse(setup))
               if isinstance(n, ast.Constant) and isinstance(n.value, str) and ' = ' in n.value}
    assert set(EXECUTABLES.values()) <= scripts
    assert "('share/' + package_name + '/launch', glob('launch/*.launch.py'))" in setup


def test_bad_launch_arguments_are_one_line(launch_file, tmp_path):
    with pytest.raises(ValueError, match="realtime: must be true or false, got 'yes'"):
        launch_file.run_argv({'realtime': 'yes'})
    with pytest.raises(RuntimeError) as exc:
        launch_file.node_table({'duration': '1', 'out': str(tmp_path / 'r.mcap')})
    assert str(exc.value) == ('gear_hil.launch.py: --settle: must be below duration_s (1 s), '
                              'got 5')
    assert not (tmp_path / 'r.mcap').exists()
    with pytest.raises(RuntimeError, match=r'^gear_hil\.launch\.py: argument --grade: '
                       r'invalid choice: .Z. \(choose from'):
        launch_file.node_table({'grade': 'Z'})


@pytest.mark.parametrize('flag', [['--part', 'rig'], ['--scenario', 'faults.yaml'],
                                  ['--live']])
def test_what_needs_gear_hil_run_itself_is_refused_by_the_launch_table(tmp_path, flag):
    from gear_hil.base.errors import CommandLineError
    from gear_hil.cli.run import plan_of

    with pytest.raises(CommandLineError, match=f'^{flag[0]}: not in a launch file; use '
                       'gear-hil run$'):
        plan_of(['--duration', '1', '--settle', '0.2', '--out', str(tmp_path / 'r.mcap'),
                 *flag])
    assert list(tmp_path.iterdir()) == []


def test_launch_ros_loads_the_description_with_the_tables_nodes(launch_file, tmp_path):
    pytest.importorskip('launch_ros', reason='launch_ros is not on PyPI; a ROS 2 install has it')
    from launch import LaunchContext
    from launch.actions import OpaqueFunction

    context = LaunchContext()
    values = {'controller': 'lqr', 'duration': '1', 'settle': '0.2',
              'out': str(tmp_path / 'run.mcap')}
    context.launch_configurations.update(values)
    nodes = []
    for entity in launch_file.generate_launch_description().entities:
        actions = entity.visit(context)  # a DeclareLaunchArgument sets its default
        if isinstance(entity, OpaqueFunction):
            nodes = actions
    plan, table = launch_file.node_table(values)
    shutil.rmtree(plan.log_dir)
    assert len(nodes) == len(table) == 4
    for node, row in zip(nodes, table):
        node._perform_substitutions(context)
        assert node.node_package == 'gear_hil'
        assert node.node_executable == row.executable
        assert node.node_name.rsplit('/', 1)[1] == row.name
    assert [n.name for n in table] == ['recorder_node', 'runway_node', 'central_controller',
                                       'plant_node']

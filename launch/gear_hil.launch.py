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

"""The distributed HIL of ``gear-hil run``, started by ``ros2 launch``.

    ros2 launch gear_hil gear_hil.launch.py grade:=D speed:=18 mode:=active \\
        controller:=pid realtime:=false out:=bags/run.mcap

The same processes, parameters and remappings as ``gear-hil run`` with the same options
(gear_hil.cli.run.plan_of, gear_hil.stack.run.stack_nodes: one table for both), each a
launch_ros Node of package gear_hil (the console scripts in lib/gear_hil), on the domain
of the launching shell. The launch ends when the run does: in lockstep once the recorder
holds every step and exits, in real time once the plant has run its steps (the recorder
then closes the file on the SIGINT of the shutdown).
"""

import os

#: Launch argument -> (``gear-hil run`` option, default, description). An empty value
#: leaves the option out (gear-hil run's default).
ARGUMENTS = {
    'grade': ('--grade', 'D', 'runway roughness grade A..E'),
    'speed': ('--speed', '18', 'taxi speed, m/s'),
    'mode': ('--mode', 'active', 'passive or active'),
    'controller': ('--controller', '', 'control law of mode active: pid (default), skyhook, '
                   'compensated-skyhook, lqr, an entry point or module:Class'),
    'realtime': ('--realtime', 'false', 'true: step on the wall clock; false: lockstep'),
    'rate': ('--rate', '', 'real-time step rate, Hz (default 1/dt, 1000)'),
    'duration': ('--duration', '30', 'simulated time, s'),
    'settle': ('--settle', '5', 'initial time left out of the statistics, s'),
    'out': ('--out', '', 'recording to create (default bags/run-<time>.mcap; never '
            'overwritten)'),
    'params_file': ('--params', '', 'YAML with airframe / actuator / controller / runway '
                    'sections (as gear-hil run --params)'),
}


def run_argv(values):
    """Return the ``gear-hil run`` options of the launch arguments ``values`` (name -> str)."""
    argv = []
    for name, (flag, default, _) in ARGUMENTS.items():
        value = values.get(name, default).strip()
        if flag == '--realtime':
            if value.lower() not in ('true', 'false'):
                raise ValueError(f"realtime: must be true or false, got '{value}'")
            argv += [flag] if value.lower() == 'true' else []
        elif value:
            argv += [flag, value]
    return argv


def node_table(values):
    """Return the run's plan and its processes (gear_hil.stack.run.StackNode) for ``values``.

    Bad input raises RuntimeError with gear-hil run's one line (launch prints it).
    """
    from gear_control.errors import LawError
    from gear_hil.base.errors import GearHilError, ParameterError
    from gear_hil.cli.api import flag_message
    from gear_hil.cli.run import plan_of
    from runway_gen.errors import RunwayError

    try:
        plan = plan_of(run_argv(values))
    except ParameterError as exc:
        raise RuntimeError(f'gear_hil.launch.py: {flag_message(exc)}') from None
    except (GearHilError, LawError, RunwayError, ValueError) as exc:
        raise RuntimeError(f'gear_hil.launch.py: {exc}') from None
    return plan, plan.nodes


def _nodes(context):
    from launch.actions import Shutdown
    from launch_ros.actions import Node

    values = {name: context.perform_substitution(_config(name)) for name in ARGUMENTS}
    plan, table = node_table(values)
    realtime = '--realtime' in run_argv(values)
    last = 'plant_node' if realtime else 'recorder_node'
    env = {'PYTHONUNBUFFERED': '1',
           'OPENBLAS_NUM_THREADS': os.environ.get('OPENBLAS_NUM_THREADS', '1')}

    def on_exit(name):
        # The run ends with its last process, or with any process that fails (a failed
        # plant or controller: the recorder would wait for steps that never come).
        def handle(event, _context):
            if event.returncode:
                return Shutdown(reason=f'{name} exited with code {event.returncode}')
            return Shutdown(reason=f'{last} ended') if name == last else None
        return handle

    return [Node(package='gear_hil', executable=node.executable, name=node.name,
                 exec_name=node.name, parameters=[str(plan.params_file)],
                 remappings=list(node.remaps),
                 prefix=f'nice -n {node.nice}' if node.nice else None, output='screen',
                 additional_env=env, on_exit=on_exit(node.name))
            for node in table]


def _config(name):
    from launch.substitutions import LaunchConfiguration

    return LaunchConfiguration(name)


def generate_launch_description():
    """Return the launch description: the arguments, and the nodes they resolve to."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (_, default, text) in ARGUMENTS.items()),
        OpaqueFunction(function=_nodes),
    ])

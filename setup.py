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

"""Build script for the gear_hil ament_python package."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'gear_hil'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/controllers', glob('config/controllers/*.yaml')),
        # PlotJuggler and Foxglove layouts (docs/analysis.md, "Looking at a run")
        ('share/' + package_name + '/config/layouts', glob('config/layouts/*')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    # The paper page's template and phrases (gear_hil.analysis.paper_page), read with
    # importlib.resources.
    package_data={'gear_hil.analysis': ['templates/*.tmpl']},
    # What the offline tool needs (simulate, analyze, report, paper, ...): `pip install .`.
    # Compatible ranges, lower bounds at Ubuntu 24.04's packages (what rosdep installs for
    # ROS 2 Jazzy); the tested versions are pinned in requirements.txt.
    install_requires=[
        'lz4>=4.0',
        'matplotlib>=3.6',
        'mcap>=1.6',
        'mcap-ros2-support>=0.6',
        'numpy>=1.26',
        'PyYAML>=6.0',
        'scipy>=1.11',
        'setuptools',
        'zstandard>=0.22',
    ],
    zip_safe=True,
    maintainer='gear_hil maintainers',
    maintainer_email='maintainers@gear-hil.invalid',
    description='Hardware-in-the-loop stack for active aircraft landing gear.',
    license='Apache-2.0',
    python_requires='>=3.10',
    extras_require={
        # The DDS stack (gear-hil run, conformance, the nodes) from ROS 2 Jazzy's PyPI wheels.
        'ros': ['ros-jazzy-common-interfaces>=5.3', 'ros-jazzy-rclpy[fastrtps]>=7.1'],
        # gear-hil run --live: the run streamed to Foxglove over WebSocket (live_node).
        'live': ['foxglove-sdk>=0.30'],
        # The test tools, linters and colcon of the test suite (tested versions:
        # requirements.txt; the suite's DDS tests need .[ros] too).
        'test': ['colcon-core', 'colcon-ros', 'flake8', 'flake8-builtins',
                 'flake8-comprehensions', 'flake8-docstrings', 'flake8-import-order',
                 'flake8-quotes', 'hypothesis', 'import-linter', 'pydocstyle', 'pytest',
                 'pytest-xdist', 'ros-jazzy-ament-flake8', 'rosbags', 'websockets'],
    },
    entry_points={
        'console_scripts': [
            # Nodes (ros2 run gear_hil <name>)
            'runway_node = runway_gen.node:main',
            'plant_node = gear_sim.node:main',
            'pid_node = gear_control.node:main',
            'central_controller_node = gear_hil.nodes.central:main',
            'recorder_node = gear_hil.nodes.recorder:main',
            'fault_node = gear_hil.nodes.fault:main',
            'live_node = gear_hil.nodes.live:main',
            # Command-line tool: one verb per module of gear_hil.cli (gear-hil --help)
            'gear-hil = gear_hil.cli.main:main',
        ],
    },
)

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

"""live_node's refusals (its stream: test/gear_hil/stack/test_run.py, gear-hil run --live)."""

import socket
import subprocess
import sys

import pytest


@pytest.mark.ros
def test_a_port_in_use_stops_live_node_with_one_line_and_code_2():
    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = subprocess.run([sys.executable, '-m', 'gear_hil.nodes.live', '--ros-args', '-p',
                               f'port:={port}'], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines[-1] == (f'[live_node] invalid parameter port: cannot listen on '
                         f'127.0.0.1:{port}: Address already in use (os error 98)')
    assert 'Traceback' not in proc.stderr

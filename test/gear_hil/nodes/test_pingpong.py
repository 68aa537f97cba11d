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

"""The ping-pong baseline of the bench: it runs between two processes and stops cleanly."""

import os
import signal
import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros  # starts node processes over DDS


def test_ping_pong_round_trips_and_the_pong_stops_on_sigint():
    env = os.environ.copy()
    cmd = [sys.executable, '-m', 'gear_hil.nodes.pingpong']
    pong = subprocess.Popen(cmd + ['pong', '0', 'events'], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ping = subprocess.run(cmd + ['ping', '50', 'events'], env=env, capture_output=True,
                              text=True, timeout=120)
    finally:
        pong.send_signal(signal.SIGINT)
        try:
            _, err = pong.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            pong.kill()
            pong.communicate()
            raise
    assert ping.returncode == 0, ping.stderr
    rate, p50, p99 = (float(v) for v in ping.stdout.split())
    assert rate > 0 and 0 < p50 <= p99
    assert pong.returncode == 0 and 'Traceback' not in err

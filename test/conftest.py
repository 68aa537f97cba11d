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

"""Test-session isolation, markers, and the rclpy harness of the node-level tests.

The ROS domain (our own) and localhost-only discovery are set before anything imports
rclpy, so every node and process started by the suite stays off other sessions' DDS
traffic. This file imports no rclpy: the ``ros`` fixture, which gives each node-level test
its own rclpy context, imports it when a test asks for it, and marks that test ``ros``.
Markers (pytest.ini): ``ros`` needs DDS, ``slow`` starts the six-process stack;
``make check`` runs the rest. ``gear_hil_cli`` runs the command line in a subprocess, and
``page`` is one small run of ``gear-hil paper`` for the tests of its page.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

# GEAR_HIL_TEST_DOMAIN_ID pins it, for sessions run side by side on one machine. Under
# pytest-xdist (``make check`` runs ``-n 2``) each worker takes a domain of its own after
# the controller's, which it inherits: no worker sees another's processes as its strays.
_WORKER = os.environ.get('PYTEST_XDIST_WORKER')  # gw0, gw1, ...
if _WORKER and os.environ.get('ROS_DOMAIN_ID', '').isdigit():
    os.environ['ROS_DOMAIN_ID'] = str(int(os.environ['ROS_DOMAIN_ID']) + 1 + int(_WORKER[2:]))
else:
    os.environ['ROS_DOMAIN_ID'] = os.environ.get('GEAR_HIL_TEST_DOMAIN_ID',
                                                 str(110 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)
# As from a terminal: a script that runs the suite in the background hands it SIGINT
# ignored, and every stand-in process the tests start (and stop by SIGINT) would inherit
# that. A handled signal is reset to its default action at exec.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

from hypothesis import HealthCheck, settings  # noqa: E402
import pytest  # noqa: E402

#: How long ``ros.spin_until`` waits by default (the node-level tests rely on it).
DEADLINE_S = 10.0
ROOT = Path(__file__).resolve().parents[1]

# Property-based tests: a fixed, modest number of examples, the same every run (CI
# stability), no per-example deadline (no wall-clock assertion) and no example database
# written into the tree. HYPOTHESIS_PROFILE=thorough explores more, randomly.
settings.register_profile('gear_hil', max_examples=200, deadline=None, derandomize=True,
                          database=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile('thorough', max_examples=5000, deadline=None, database=None)
settings.load_profile(os.environ.get('HYPOTHESIS_PROFILE', 'gear_hil'))


@pytest.fixture(scope='session', autouse=True)
def _run_folders_under_pytest_tmp(tmp_path_factory):
    """Let the processes the suite starts make their run folders under pytest's tmp dir.

    ``gear-hil run`` keeps a log folder per run (tempfile.mkdtemp); pointing TMPDIR of the
    children there keeps /tmp clean, and pytest keeps the last few sessions' for reading.
    """
    runs = tmp_path_factory.mktemp('runs')
    old = os.environ.get('TMPDIR')
    os.environ['TMPDIR'] = str(runs)
    yield runs
    if old is None:
        os.environ.pop('TMPDIR', None)
    else:
        os.environ['TMPDIR'] = old


#: The checks the kit's own delay can fail (docs/hardware.md, "Rates and the kit's own
#: delay"), and only when the report notes that the kit ran behind while the plant kept
#: time: the rates, whatever they measured; the step responses and the recovery only as
#: "too few to judge" (the samples commanded in time), never as "never followed" or slow.
#: "stamps track the wall clock" is never forgiven (the note requires it to hold).
KIT_RATE_CHECKS = ('rate /clock', 'rate /gear/nose/strut', 'rate /gear/left_main/strut',
                   'rate /gear/right_main/strut')
KIT_RESPONSE_CHECKS = ('response to a +valve step', 'response to a -valve step',
                       'recovery when commands return')


def kit_forgives(name: str, measured: str, notes) -> bool:
    """Return whether a failed check may be the kit's own delay (see KIT_RATE_CHECKS)."""
    from gear_hil.stack.conformance_run import KIT_LATE_NOTE

    if not any(n.startswith(KIT_LATE_NOTE) for n in notes):
        return False
    if name in KIT_RATE_CHECKS:
        return True
    return name in KIT_RESPONSE_CHECKS and 'too few to judge' in measured and \
        measured.endswith('(the loop ran late)')


@pytest.fixture(scope='session')
def conformance_passed():
    """Return ``check(doc)``: assert that a kit report (``--json``) says the bridge conforms.

    Every check passed; or each failed one is forgiven by :func:`kit_forgives` (the kit
    noted that it ran behind the plant, which kept time: this shared machine starved the
    kit). Returns whether every check passed.
    """
    def check(doc) -> bool:
        failed = {c['name']: c['measured'] for c in doc['checks'] if not c['passed']}
        blamed = {n: m for n, m in failed.items() if not kit_forgives(n, m, doc['notes'])}
        assert not blamed, (blamed, failed, doc['notes'], doc['exit_codes'])
        return not failed
    return check


@pytest.fixture(scope='session')
def gear_hil_cli():
    """Return a function running ``gear-hil ARGS...`` in a subprocess (``-m gear_hil.cli.main``).

    It returns the CompletedProcess (text output captured), run from the repository root;
    ``env`` holds variables set on top of this process's environment.
    """
    def run(*args, timeout=240, env=None):
        return subprocess.run([sys.executable, '-m', 'gear_hil.cli.main', *map(str, args)],
                              cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                              env={**os.environ, **(env or {})})
    return run


class Ros:
    """One rclpy context with an executor; builds nodes and spins until a condition holds."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.nodes = []

    def add(self, node):
        """Track ``node`` for teardown and add it to the executor."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def build(self, cls, **params):
        """Build ``cls`` with ``params`` as overrides; a node that raises is still destroyed."""
        from rclpy.parameter import Parameter

        built = []

        class Tracked(cls):
            def __init__(self, **kwargs):
                built.append(self)
                super().__init__(**kwargs)

        overrides = [Parameter(k, value=v) for k, v in params.items()]
        try:
            return self.add(Tracked(context=self.ctx, parameter_overrides=overrides))
        except BaseException:
            self.nodes.extend(built)
            raise

    def peer(self, name):
        """Return a plain test node in this context."""
        from rclpy.node import Node

        return self.add(Node(name, context=self.ctx))

    def spin_until(self, cond, timeout_s=DEADLINE_S):
        """Spin until ``cond()`` is true; return its final value."""
        end = time.monotonic() + timeout_s
        while not cond() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return cond()

    def close(self):
        """Destroy every node and shut the context down."""
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.ctx.try_shutdown()


@pytest.fixture
def users_law(tmp_path):
    """Return a folder holding soft_strut.py, the user's law of docs/controllers.md as written."""
    import re

    text = (ROOT / 'docs' / 'controllers.md').read_text(encoding='utf-8')
    law = re.findall(r'```python\n(.*?)```', text, re.S)[0]
    assert 'class SoftStrut:' in law
    folder = tmp_path / 'users_law'
    folder.mkdir()
    (folder / 'soft_strut.py').write_text(law, encoding='utf-8')
    return folder


@pytest.fixture
def ros():
    env = Ros()
    yield env
    env.close()


@pytest.fixture(autouse=True)
def _no_process_left_behind(request):
    """After a test that talks DDS, stop what it left in the domain and fail it for that.

    A test that times out or fails part-way can leave ``gear-hil run``'s children (each in
    a session of its own) running; they would talk to every later test in this domain.
    """
    yield
    if not any(request.node.get_closest_marker(m) for m in ('ros', 'slow')):
        return
    left = _stop_strays()
    assert not left, 'processes left behind, stopped by pid:\n  ' + '\n  '.join(left)


def pytest_collection_modifyitems(config, items):
    """Mark every test that uses the ``ros`` fixture ``ros`` (it needs DDS)."""
    for item in items:
        if 'ros' in getattr(item, 'fixturenames', ()):
            item.add_marker(pytest.mark.ros)


#: The options of the ``page`` fixture's run of ``gear-hil paper``.
PAPER_ARGS = ['--seeds', '2', '--duration', '2', '--settle', '1', '--dt', '0.004', '--quiet']


@pytest.fixture(scope='session')
def page(tmp_path_factory):
    """One small run of the whole command (2 seeds, 2 s, dt 4 ms)."""
    from gear_hil.cli.main import main

    d = tmp_path_factory.mktemp('paper')
    out, figures = d / 'results.md', d / 'figures'
    assert main(['paper', *PAPER_ARGS, '--out', str(out), '--figures', str(figures)]) == 0
    return {'dir': d, 'out': out, 'figures': figures,
            'text': out.read_text(encoding='utf-8')}


def _strays() -> list[str]:
    """Return the other processes (not this one or its ancestors) in this session's domain."""
    mine = {os.getpid()}
    pid = os.getpid()
    while pid > 1:
        try:
            pid = int(open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            break
        mine.add(pid)
    marker = f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}'.encode()
    found = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit() or int(entry) in mine:
            continue
        try:
            if marker in open(f'/proc/{entry}/environ', 'rb').read().split(b'\0'):
                cmd = open(f'/proc/{entry}/cmdline', 'rb').read().replace(b'\0', b' ')
                found.append(f'{entry}: {cmd.decode(errors="replace")[:120]}')
        except OSError:
            pass
    return found


def _stop_strays(grace_s: float = 10.0) -> list[str]:
    """Stop this domain's stray processes by pid (SIGINT, then SIGKILL); return them."""
    import signal

    strays = _strays()
    for line in strays:
        try:
            os.kill(int(line.split(':', 1)[0]), signal.SIGINT)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + grace_s
    while _strays() and time.monotonic() < deadline:
        time.sleep(0.1)
    for line in _strays():
        try:
            os.kill(int(line.split(':', 1)[0]), signal.SIGKILL)
        except ProcessLookupError:
            pass
    return strays


def pytest_sessionfinish(session, exitstatus):
    """Fail the run if any process started by the suite is still alive."""
    deadline = time.monotonic() + 5.0
    strays = _strays()
    while strays and time.monotonic() < deadline:
        time.sleep(0.2)
        strays = _strays()
    if strays:
        print('\nprocesses left behind by the test suite:\n  ' + '\n  '.join(strays))
        session.exitstatus = 1

"""Test-session isolation, markers, and the rclpy harness of the node-level tests.

The ROS domain (our own) and localhost-only discovery are set before anything imports
rclpy, so every node and process started by the suite stays off other sessions' DDS
traffic. This file imports no rclpy: the ``ros`` fixture, which gives each node-level test
its own rclpy context, imports it when a test asks for it, and marks that test ``ros``.
Markers (pytest.ini): ``ros`` needs DDS, ``slow`` starts the six-process stack;
``make check`` runs the rest.
"""

import os
import time

# GEAR_HIL_TEST_DOMAIN_ID pins it, for sessions run side by side on one machine.
os.environ['ROS_DOMAIN_ID'] = os.environ.get('GEAR_HIL_TEST_DOMAIN_ID',
                                             str(110 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)

from hypothesis import HealthCheck, settings  # noqa: E402
import pytest  # noqa: E402

DEADLINE_S = 10.0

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
def ros():
    env = Ros()
    yield env
    env.close()


def pytest_collection_modifyitems(config, items):
    """Mark every test that uses the ``ros`` fixture ``ros`` (it needs DDS)."""
    for item in items:
        if 'ros' in getattr(item, 'fixturenames', ()):
            item.add_marker(pytest.mark.ros)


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

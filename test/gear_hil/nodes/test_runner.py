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

"""Tests of gear_hil.nodes.runner.run_node: init, spin until done, exit code, clean shutdown."""

import os
import signal
import subprocess
import sys

from gear_hil.base.errors import GearHilError, ParameterError
from gear_hil.nodes.runner import run_node
import pytest
import rclpy
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.task import Future

pytestmark = pytest.mark.ros  # starts node processes over DDS


@pytest.fixture(autouse=True)
def default_context():
    """Check that the default context (run_node's) is down before and after a test."""
    assert not rclpy.ok()
    yield
    still_up = rclpy.ok()
    rclpy.try_shutdown()
    assert not still_up, 'run_node left the default context initialised'


class Tiny(Node):
    """A node whose ``done`` future a timer completes after three ticks."""

    NODE_NAME = 'tiny_node'

    def __init__(self, with_done=True):
        super().__init__(self.NODE_NAME)
        self.exit_code = self.declare_parameter('code', 3).value
        self.ticks = 0
        self.closed = 0
        if with_done:
            self.done = Future()
        self.create_timer(0.01, self._tick)

    def _tick(self):
        self.ticks += 1
        if self.ticks == 3:
            self.finish()

    def finish(self):
        """Complete ``done``."""
        self.done.set_result(True)

    def close(self):
        """Count the calls."""
        self.closed += 1


def factory_of(cls, built, **kwargs):
    """Return a factory that builds ``cls`` and remembers the node."""
    def factory():
        node = cls(**kwargs)
        built.append(node)
        return node
    factory.NODE_NAME = cls.NODE_NAME
    return factory


def assert_destroyed(node):
    """Check that the node's handle is gone."""
    with pytest.raises(_rclpy.InvalidHandle):
        node.get_name()


def test_returns_the_exit_code_once_done_and_shuts_down():
    built = []
    assert run_node(factory_of(Tiny, built), args=['tiny']) == 3
    assert not rclpy.ok()
    (node,) = built
    assert node.ticks == 3 and node.done.result() is True
    assert node.closed == 1
    assert_destroyed(node)


def test_ros_arguments_reach_the_node():
    built = []
    code = run_node(factory_of(Tiny, built), args=['tiny', '--ros-args', '-p', 'code:=5'])
    assert code == 5 and built[0].get_parameter('code').value == 5
    assert not rclpy.ok()


def test_a_node_class_is_a_factory():
    assert run_node(Tiny, args=['tiny']) == 3
    assert not rclpy.ok()


class Shutdown(Tiny):
    """No ``done`` future: it shuts the context down from a timer."""

    def finish(self):
        """Shut rclpy down, as a signal handler would."""
        rclpy.shutdown()


def test_without_done_spins_until_shutdown(capfd):
    built = []
    factory = factory_of(Shutdown, built, with_done=False)
    assert run_node(factory, args=['tiny', '--ros-args', '-p', 'code:=0']) == 0
    assert not rclpy.ok()
    assert built[0].ticks == 3 and built[0].closed == 1
    assert_destroyed(built[0])
    assert 'Traceback' not in capfd.readouterr().err


class Interrupted(Tiny):
    """Ctrl-C lands while a callback runs."""

    def finish(self):
        """Raise as Python's SIGINT handler does."""
        raise KeyboardInterrupt


def test_keyboard_interrupt_ends_the_spin_and_cleans_up():
    built = []
    assert run_node(factory_of(Interrupted, built), args=['tiny']) == 0
    assert not rclpy.ok()
    assert built[0].ticks == 3 and built[0].closed == 1
    assert_destroyed(built[0])


class Terminated(Tiny):
    """SIGTERM arrives during the spin."""

    def finish(self):
        """Signal this process: run_node's handler ends the spin."""
        os.kill(os.getpid(), signal.SIGTERM)


def test_sigterm_ends_the_spin_quietly(capfd):
    built = []
    assert run_node(factory_of(Terminated, built), args=['tiny']) == 0
    assert not rclpy.ok()
    assert built[0].closed == 1 and not built[0].done.done()
    assert_destroyed(built[0])
    err = capfd.readouterr().err
    assert 'Traceback' not in err and 'Exception' not in err


#: A node that sends itself a signal from inside a timer callback, then goes on running
#: Python code there: where rclpy's handlers would raise a KeyboardInterrupt (inside a C++
#: EventsExecutor callback, which aborted the process when it was registering entities).
SIGNAL_IN_A_CALLBACK = """
import os, signal, sys
from gear_hil.nodes.runner import run_node
from rclpy.node import Node

class SignalledNode(Node):
    def __init__(self):
        super().__init__('signalled')
        self.timer = self.create_timer(0.01, self.on_timer)

    def on_timer(self):
        os.kill(os.getpid(), getattr(signal, sys.argv[1]))
        total = sum(i * i for i in range(100_000))  # a KeyboardInterrupt would land here
        print('callback finished', total > 0, flush=True)
        self.timer.cancel()  # once

sys.exit(run_node(SignalledNode, []))
"""


@pytest.mark.parametrize('sig', ['SIGINT', 'SIGTERM'])
def test_a_signal_inside_a_callback_raises_nothing_and_ends_the_spin(sig):
    proc = subprocess.run([sys.executable, '-c', SIGNAL_IN_A_CALLBACK, sig],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout == 'callback finished True\n', proc.stdout + proc.stderr
    assert 'Traceback' not in proc.stderr and 'Exception' not in proc.stderr, proc.stderr


class BadParameter(Node):
    """Raises like a node shell given a bad parameter."""

    NODE_NAME = 'bad_node'

    def __init__(self):
        super().__init__(self.NODE_NAME)
        raise ParameterError('gear', "must be one of nose, left_main, right_main, got 'tail'")


def test_parameter_error_returns_2_and_one_line_on_stderr(capfd):
    assert run_node(BadParameter, args=['bad']) == 2
    assert not rclpy.ok()
    err = capfd.readouterr().err
    assert err == ('[bad_node] invalid parameter gear: must be one of nose, left_main, '
                   "right_main, got 'tail'\n")


def test_parameter_error_of_a_plain_function_factory(capfd):
    def factory():
        raise ParameterError('dt_s', 'must be <= 0.1, got 0.5')

    assert run_node(factory, args=['x']) == 2
    assert not rclpy.ok()
    assert capfd.readouterr().err == '[node] invalid parameter dt_s: must be <= 0.1, got 0.5\n'


def test_other_gear_hil_error_returns_1_and_one_line(capfd):
    def factory():
        raise GearHilError('run.mcap: file exists')

    factory.NODE_NAME = 'recorder_node'
    assert run_node(factory, args=['x']) == 1
    assert not rclpy.ok()
    assert capfd.readouterr().err == '[recorder_node] run.mcap: file exists\n'


def test_lean_node_options_keep_explicit_ones():
    from gear_hil.nodes.runner import lean
    from rclpy.parameter import Parameter

    out = lean({'parameter_overrides': [Parameter('gear', value='nose')]})
    assert out['start_parameter_services'] is False and out['enable_rosout'] is False
    assert [(p.name, p.value) for p in out['parameter_overrides']] == [
        ('gear', 'nose'), ('start_type_description_service', False)]
    mine = lean({'enable_rosout': True,
                 'parameter_overrides': [Parameter('start_type_description_service',
                                                   value=True)]})
    assert mine['enable_rosout'] is True
    assert [(p.name, p.value) for p in mine['parameter_overrides']] == [
        ('start_type_description_service', True)]


def test_rosout_is_on_only_with_ros_2s_enable_rosout_logs_flag(monkeypatch):
    from gear_hil.nodes.runner import lean, rosout_requested

    monkeypatch.setattr('sys.argv', ['plant_node', '--ros-args', '-r', '__node:=plant_node'])
    assert not rosout_requested() and lean({})['enable_rosout'] is False
    assert rosout_requested(['--ros-args', '--enable-rosout-logs'])
    assert lean({'cli_args': ['--ros-args', '--enable-rosout-logs']})['enable_rosout'] is True
    assert not rosout_requested(['--enable-rosout-logs'])  # not a ROS argument there
    monkeypatch.setattr('sys.argv', ['plant_node', '--ros-args', '--enable-rosout-logs'])
    assert lean({})['enable_rosout'] is True  # ros2 run ... --ros-args --enable-rosout-logs


def test_realtime_priority_covers_every_thread_and_later_ones():
    # In a child interpreter, so that this test process keeps its normal scheduling.
    code = """
import os, threading, time
from gear_hil.nodes.runner import realtime_priority
t = threading.Thread(target=time.sleep, args=(2,), daemon=True)
t.start()
refused = realtime_priority(10)
if refused:
    print('refused', os.sched_getscheduler(0) == os.SCHED_OTHER)
else:
    tids = [int(x) for x in os.listdir('/proc/self/task')]
    fifo = all(os.sched_getscheduler(x) == os.SCHED_FIFO
               and os.sched_getparam(x).sched_priority == 10 for x in tids)
    later = []
    t2 = threading.Thread(target=lambda: later.append(os.sched_getscheduler(0)))
    t2.start()
    t2.join()
    print('granted', len(tids) >= 2 and fifo, later == [os.SCHED_FIFO])
"""
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    words = proc.stdout.split()
    # Granted (root or CAP_SYS_NICE): every thread FIFO, and a thread started later too.
    # Refused: the reason is returned and nothing changed.
    assert words in (['granted', 'True', 'True'], ['refused', 'True']), proc.stdout


def test_wait_for_acks_true_once_readers_acknowledged_false_when_nobody_can(ros):
    from gear_hil.contract import messages as itf
    from gear_hil.nodes.runner import wait_for_acks

    writer, reader = ros.peer('acks_writer'), ros.peer('acks_reader')
    got = []
    itf.subscription_factory(reader, False)(itf.CLOCK, got.append)
    pub = itf.publisher_factory(writer, False)(itf.CLOCK)
    assert ros.spin_until(lambda: pub.get_subscription_count() == 1)
    pub.publish(itf.clock_msg(5))
    assert ros.spin_until(lambda: got)
    assert wait_for_acks(writer, [pub], 2.0) is True
    assert wait_for_acks(writer, [pub], 0.0) is False  # no time left: says so


def test_realtime_priority_refused_part_way_leaves_no_thread_switched(monkeypatch):
    from gear_hil.nodes import runner as node_util

    calls = []

    def fake(tid, policy, param):
        calls.append((tid, policy))
        if len([c for c in calls if c[1] == os.SCHED_FIFO]) == 2:
            raise PermissionError(1, 'Operation not permitted')

    monkeypatch.setattr(node_util.os, 'listdir', lambda path: ['11', '12', '13'])
    monkeypatch.setattr(node_util.os, 'sched_setscheduler', fake)
    refused = node_util.realtime_priority(10)
    assert 'not permitted' in refused
    # Thread 11 was switched, 12 refused, 13 never tried; 11 is put back.
    assert calls == [(11, os.SCHED_FIFO), (12, os.SCHED_FIFO), (11, os.SCHED_OTHER)]


# --- Bad input at start-up (issue 5 item 6) and localhost by default (item 7). -----------

@pytest.mark.parametrize('name, content, ros_args, needle', [
    ('unknown -p', None, ['-p', 'cdoe:=5'], 'invalid parameter cdoe: unknown parameter'),
    ('unknown key in a params file', 'tiny_node:\n  ros__parameters:\n    code: 1\n'
     '    wings: 2\n', ['--params-file', 'FILE'], 'invalid parameter wings: unknown parameter'),
    ('string for an int', None, ['-p', 'code:=abc'], 'invalid parameter code: Trying to set '
     "parameter 'code' to 'abc' of type 'STRING', expecting type 'INTEGER'"),
    ('list for an int', None, ['-p', 'code:=[1,2]'], "of type 'INTEGER_ARRAY', expecting "
     "type 'INTEGER'"),
    ('params file syntax', 'tiny_node:\n  ros__parameters: [1, 2\n', ['--params-file', 'FILE'],
     'cannot start: cannot parse params file FILE at line 3'),
    ('params file not a mapping', '- 1\n', ['--params-file', 'FILE'],
     'cannot start: params file FILE must hold a mapping at the top level'),
    ('params file missing', 'MISSING', ['--params-file', 'FILE'],
     'cannot start: cannot read params file FILE: No such file or directory'),
    ('params file binary', b'\xff\xfe\x00junk', ['--params-file', 'FILE'],
     'cannot start: cannot read params file FILE: not UTF-8 text'),
    ('mixed-type list', None, ['-p', 'x:=[1, "a"]'],
     "cannot start: failed to initialize rcl: Couldn't parse parameter override rule"),
    ('unknown ROS argument', None, ['--bogus'], 'cannot start: unknown ROS argument(s) --bogus'),
])
def test_bad_start_up_input_returns_2_and_one_line(capfd, tmp_path, name, content, ros_args,
                                                   needle):
    path = tmp_path / 'p.yaml'
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None and content != 'MISSING':
        path.write_text(content)
    built = []
    args = ['tiny', '--ros-args', *(a.replace('FILE', str(path)) for a in ros_args)]
    assert run_node(factory_of(Tiny, built), args=args) == 2
    assert not rclpy.ok()
    # rcl's own log lines aside (its ERROR, and a WARN when an earlier test's node had the
    # same name): ours is the one line that names the node.
    lines = [ln for ln in capfd.readouterr().err.splitlines()
             if not ln.startswith(('[ERROR] [', '[WARN] ['))]
    assert lines == [lines[0]] and lines[0].startswith('[tiny_node] ')
    assert needle.replace('FILE', str(path)) in lines[0]
    assert ', at /' not in lines[0]  # rcl's source locations are cut
    for node in built:
        assert_destroyed(node)


@pytest.mark.parametrize('value, needle', [
    ('233', 'ROS_DOMAIN_ID: must be an integer in 0..232'),
    ('-1', 'ROS_DOMAIN_ID: must be an integer in 0..232'),
    ('abc', "ROS_DOMAIN_ID: must be an integer, got 'abc'"),
])
def test_a_bad_domain_id_returns_2_before_init(monkeypatch, capfd, value, needle):
    monkeypatch.setenv('ROS_DOMAIN_ID', value)
    assert run_node(Tiny, args=['tiny']) == 2
    assert not rclpy.ok()
    assert capfd.readouterr().err == f'[tiny_node] cannot start: {needle}' + (
        '' if value == 'abc' else f' (0..101 avoids Linux ephemeral ports), got {value}') + '\n'


def test_ros_params_files_finds_only_ros_arguments():
    from gear_hil.nodes.runner import ros_params_files

    assert ros_params_files(['x', '--params-file', 'no', '--ros-args', '--params-file', 'a',
                             '-p', 'k:=1', '--params-file', 'b', '--', '--params-file', 'c',
                             '--ros-args', '--params-file', 'd']) == ['a', 'b', 'd']


def test_unset_discovery_range_defaults_to_localhost_and_says_so(monkeypatch, capfd):
    from gear_hil.nodes.runner import default_to_localhost

    seen = []

    class Looks(Tiny):
        def __init__(self):
            seen.append(os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'))
            super().__init__()

    monkeypatch.delenv('ROS_AUTOMATIC_DISCOVERY_RANGE')
    assert run_node(Looks, args=['tiny']) == 3
    assert seen == ['LOCALHOST']  # what rcl read in rclpy.init, in this process
    err = capfd.readouterr().err
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE was unset: discovery stays on LOCALHOST' in err
    assert 'SUBNET' in err and 'ROS_STATIC_PEERS' in err
    # An explicit choice stands and is not mentioned; an empty value counts as unset.
    env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    assert default_to_localhost(env) is False and env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
    env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': ''}
    assert default_to_localhost(env) is True
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')
    seen.clear()
    assert run_node(Looks, args=['tiny']) == 3
    assert seen == ['SUBNET'] and 'LOCALHOST' not in capfd.readouterr().err


NODE_MODULES = ['runway_gen.node', 'gear_sim.node', 'gear_control.node', 'gear_hil.nodes.recorder']


@pytest.mark.parametrize('module', NODE_MODULES)
def test_every_node_refuses_an_unknown_parameter_in_one_line(module, tmp_path):
    # The real entry points, as `ros2 run` starts them: one misspelt parameter is refused.
    extra = ['-p', f'output_path:={tmp_path / "r.mcap"}'] if 'recorder' in module else []
    proc = subprocess.run([sys.executable, '-m', module, '--ros-args', *extra,
                           '-p', 'dt_seconds:=0.001'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and 'Traceback' not in proc.stderr
    assert 'invalid parameter dt_seconds: unknown parameter' in proc.stderr
    assert not (tmp_path / 'r.mcap').exists()


def test_a_node_with_a_malformed_params_file_says_so_in_one_line(tmp_path):
    bad = tmp_path / 'nodes.yaml'
    bad.write_text('plant_node:\n  ros__parameters:\n    dt_s: [0.001\n')
    proc = subprocess.run([sys.executable, '-m', 'gear_sim.node', '--ros-args',
                           '--params-file', str(bad)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"[plant_node] cannot start: cannot parse params file {bad} at line 4: expected ',' "
        "or ']', but got '<stream end>'"]


def test_sros2_enforced_without_usable_keys_refuses_to_start(monkeypatch, capfd, tmp_path):
    # With ROS_SECURITY_STRATEGY=Enforce a node never falls back to plain DDS: a missing
    # enclave, or one rcl finds but the DDS cannot use (junk files here; the PyPI Fast DDS
    # has no security plugins at all), ends the start in one line, exit 2 (docs/security.md).
    monkeypatch.setenv('ROS_SECURITY_ENABLE', 'true')
    monkeypatch.setenv('ROS_SECURITY_STRATEGY', 'Enforce')
    monkeypatch.setenv('ROS_SECURITY_KEYSTORE', str(tmp_path / 'keystore'))
    args = ['tiny', '--ros-args', '--enclave', '/gear_hil/tiny_node']
    assert run_node(Tiny, args=args) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert err == [f'[tiny_node] cannot start: failed to initialize rcl: SECURITY ERROR: '
                   f"directory '{tmp_path}/keystore/enclaves/gear_hil/tiny_node' does not exist."]
    enclave = tmp_path / 'keystore' / 'enclaves' / 'gear_hil' / 'tiny_node'
    enclave.mkdir(parents=True)
    for name in ('identity_ca.cert.pem', 'cert.pem', 'key.pem', 'permissions_ca.cert.pem',
                 'governance.p7s', 'permissions.p7s'):
        (enclave / name).write_text('not a certificate\n')
    assert run_node(Tiny, args=args) == 2
    assert not rclpy.ok()
    lines = [ln for ln in capfd.readouterr().err.splitlines() if ln.startswith('[tiny_node]')]
    assert len(lines) == 1 and lines[0].startswith('[tiny_node] cannot start: ')


@pytest.mark.parametrize('how', ['params-file', '-p'])
def test_a_list_for_a_bool_is_refused_naming_the_parameter(tmp_path, how):
    if how == '-p':
        ros_args = ['-p', 'passive:=[true, false]']
    else:
        f = tmp_path / 'nodes.yaml'
        f.write_text('pid_nose:\n  ros__parameters:\n    gear: nose\n    passive: [true]\n')
        ros_args = ['--params-file', str(f)]
    proc = subprocess.run([sys.executable, '-m', 'gear_control.node', '--ros-args',
                           '-r', '__node:=pid_nose', *ros_args], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('[pid_node] invalid parameter passive: ')
    assert "of type 'BOOL_ARRAY', expecting type 'BOOL'" in lines[0]


def test_pin_to_cpus_covers_every_thread_and_later_ones():
    # In a child interpreter, so that this test process keeps every CPU.
    code = """
import os, threading, time
from gear_hil.base.errors import ParameterError
from gear_hil.nodes.runner import pin_to_cpus
t = threading.Thread(target=time.sleep, args=(2,), daemon=True)
t.start()
before = os.sched_getaffinity(0)
try:
    pin_to_cpus(frozenset({max(before) + 1}))
except ParameterError as exc:
    print('refused:', exc)
print('unchanged', os.sched_getaffinity(0) == before)
cpu = min(before)
pin_to_cpus(frozenset({cpu}))
tids = [int(x) for x in os.listdir('/proc/self/task')]
later = []
t2 = threading.Thread(target=lambda: later.append(os.sched_getaffinity(0)))
t2.start()
t2.join()
print('pinned', len(tids) >= 2, all(os.sched_getaffinity(x) == {cpu} for x in tids),
      later == [{cpu}])
"""
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    allowed = os.sched_getaffinity(0)
    from gear_hil.base.cpus import format_cpu_list
    assert lines == [f'refused: cpu_affinity: CPU {max(allowed) + 1} is not available to this '
                     f'process (it may use {format_cpu_list(allowed)})',
                     'unchanged True', 'pinned True True True']


def test_hold_cpu_dma_latency_writes_the_request_and_says_why_when_refused(tmp_path):
    import struct

    from gear_hil.nodes.runner import hold_cpu_dma_latency

    target = tmp_path / 'cpu_dma_latency'  # a stand-in file: the request is 4 bytes, s32
    target.write_bytes(b'')
    fd, refused = hold_cpu_dma_latency(7, str(target))
    assert refused is None and fd is not None
    os.close(fd)
    assert target.read_bytes() == struct.pack('i', 7)
    missing = tmp_path / 'missing'
    assert hold_cpu_dma_latency(0, str(missing)) == (
        None, f'{missing}: No such file or directory')


@pytest.mark.skipif(not os.access('/dev/cpu_dma_latency', os.W_OK),
                    reason='needs write access to /dev/cpu_dma_latency (root)')
def test_a_held_cpu_dma_latency_request_is_the_systems_while_open():
    import struct

    from gear_hil.nodes.runner import hold_cpu_dma_latency

    def current_us():
        with open('/dev/cpu_dma_latency', 'rb') as fh:  # the kernel's aggregate (smallest)
            return struct.unpack('i', fh.read(4))[0]

    fd, refused = hold_cpu_dma_latency(7)
    assert refused is None
    try:
        assert current_us() <= 7
    finally:
        os.close(fd)


@pytest.mark.parametrize('value, says', [
    ('abc', "cpu_affinity: 'abc' is not a CPU number or range"),
    ('4000', 'cpu_affinity: CPU 4000 is not available to this process'),  # a ROS integer
    ('[0,4000]', 'cpu_affinity: CPU 4000 is not available to this process'),
    ('true', 'cpu_affinity: expected a string, got True'),
])
def test_a_bad_cpu_affinity_is_refused_in_one_line(value, says):
    proc = subprocess.run([sys.executable, '-m', 'gear_control.node', '--ros-args',
                           '-r', '__node:=pid_nose', '-p', 'gear:=nose',
                           '-p', f'cpu_affinity:={value}'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f'[pid_node] invalid parameter {says}'), lines


def test_stepping_priority_puts_the_stepping_thread_one_above_the_rest():
    # In a child interpreter, so that this test process keeps its normal scheduling.
    code = """
import os, threading
from gear_hil.nodes.runner import stepping_priority

class Log:
    def info(self, m): print('info', m)
    def warning(self, m): print('warning', m)
assert stepping_priority(0, Log()) is None  # 0: normal scheduling, nothing to raise
raise_it = stepping_priority(10, Log())
if raise_it is not None:
    got = []
    def stepping():
        raise_it()
        got.append(os.sched_getparam(0).sched_priority)
    t = threading.Thread(target=stepping)
    t.start()
    t.join()
    print('stepping', got[0], 'main', os.sched_getparam(0).sched_priority)
"""
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    if lines[0].startswith('warning'):  # no CAP_SYS_NICE: said once, nothing raised
        assert lines[0].startswith('warning no real-time scheduling (') and len(lines) == 1
    else:
        assert lines == ['info every thread at SCHED_FIFO priority 10, the stepping thread at 11',
                         'stepping 11 main 10']


def test_a_node_given_a_cpu_as_an_integer_pins_every_thread_to_it():
    # The real entry point, as `ros2 run ... -p cpu_affinity:=N` starts it.
    cpu = max(os.sched_getaffinity(0))
    proc = subprocess.Popen([sys.executable, '-m', 'gear_control.node', '--ros-args',
                             '-r', '__node:=pid_nose', '-p', 'gear:=nose',
                             '-p', f'cpu_affinity:={cpu}'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    import queue
    import threading

    got: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [got.put(line) for line in proc.stdout], daemon=True).start()
    try:
        lines = []
        while not lines or 'every thread on CPU' not in lines[-1]:  # logged once pinned
            lines.append(got.get(timeout=60))  # a node that never says so fails, not hangs
        assert lines[-1].rstrip().endswith(f'every thread on CPU {cpu}'), lines
        tids = [int(t) for t in os.listdir(f'/proc/{proc.pid}/task')]
        assert len(tids) > 2  # the DDS threads too
        assert all(os.sched_getaffinity(t) == {cpu} for t in tids)
    finally:
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(30)
        while not got.empty():
            lines.append(got.get())
    assert rc == 0, ''.join(lines)


class _Log:
    """A logger that keeps what it was told."""

    def __init__(self):
        self.lines = []

    def info(self, m):
        self.lines.append(('info', m))

    def warning(self, m):
        self.lines.append(('warning', m))


def test_stepping_priority_at_99_or_refused_says_so(monkeypatch):
    from gear_hil.nodes import runner as node_util

    monkeypatch.setattr(node_util, 'realtime_priority', lambda p: None)  # granted
    log = _Log()
    assert node_util.stepping_priority(99, log) is None  # nothing above 99
    assert log.lines == [('warning', 'every thread at SCHED_FIFO priority 99: the stepping '
                          'thread cannot be raised above the rest (use 98 or less)')]
    monkeypatch.setattr(node_util, 'thread_priority', lambda p: f'refused {p}')
    log = _Log()
    node_util.stepping_priority(60, log)()  # the raise, refused in the stepping thread
    assert log.lines == [('info', 'every thread at SCHED_FIFO priority 60, the stepping '
                          'thread at 61'), ('warning', 'stepping thread left at 60 (refused 61)')]


def test_place_pins_holds_and_warns_when_the_request_is_refused(monkeypatch, tmp_path):
    from types import SimpleNamespace

    from gear_hil.nodes import runner as node_util

    pinned, log = [], _Log()
    node = SimpleNamespace(cfg=SimpleNamespace(cpu_affinity='0', cpu_dma_latency_us=5),
                           get_logger=lambda: log)
    monkeypatch.setattr(node_util, 'pin_to_cpus', pinned.append)
    target = tmp_path / 'latency'
    target.write_bytes(b'')
    monkeypatch.setattr(node_util, 'CPU_DMA_LATENCY', str(target))
    fd = node_util.place(node)
    os.close(fd)
    assert pinned == [frozenset({0})] and target.read_bytes() == b'\x05\x00\x00\x00'
    assert log.lines == [('info', 'every thread on CPU 0'),
                         ('info', 'idle CPUs held to a 5 us wake-up latency')]
    monkeypatch.setattr(node_util, 'CPU_DMA_LATENCY', str(tmp_path / 'no'))
    log.lines.clear()
    assert node_util.place(node) is None
    assert log.lines[-1] == ('warning', f'cpu_dma_latency_us not applied ({tmp_path / "no"}: '
                             'No such file or directory); idle CPUs may wake slowly')
    bare = SimpleNamespace(cfg=SimpleNamespace(cpu_affinity='', cpu_dma_latency_us=-1),
                           get_logger=lambda: log)
    log.lines.clear()
    assert node_util.place(bare) is None and log.lines == [] and len(pinned) == 2

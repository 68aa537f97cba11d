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

"""End to end: ``gear-hil run`` (six processes over DDS) against the offline simulator."""

import json
import os
from pathlib import Path
import re
import signal
import socket
import subprocess
import sys
import time

from foxglove_client import FoxgloveClient, FRAME_TIMEOUT_S, free_port  # test/support/
from gear_hil.analysis.signals import load_run
from gear_hil.bag.reader import read_run
from gear_hil.base.gears import GEARS
from gear_hil.contract.topics import CONTROLLER_STATE_TOPICS, IMU_TOPICS, STEP_TOPICS
import numpy as np
import pytest

ARGS = ['--duration', '1.5', '--settle', '0.5', '--seed', '5', '--grade', 'C', '--quiet']
#: The status of gear-hil run's supervisor (process events) on /diagnostics.
SUPERVISOR = 'gear_hil_supervisor: processes'

pytestmark = pytest.mark.slow  # starts the six-process stack


def _alive_with(marker: str) -> list[int]:
    """Pids of processes whose command line mentions ``marker`` (a unique run folder)."""
    pids = []
    for proc in Path('/proc').iterdir():
        if proc.name.isdigit():
            try:
                if marker in (proc / 'cmdline').read_bytes().decode(errors='replace'):
                    pids.append(int(proc.name))
            except OSError:
                pass
    return pids


def _assert_clean_exits(log_dir: str, stderr: str) -> None:
    """Every process stopped cleanly: no exit-code complaint, no traceback in any log."""
    assert 'exited with code' not in stderr, stderr
    for log in Path(log_dir).glob('*.log'):
        assert 'Traceback' not in log.read_text(errors='replace'), log.name


def _assert_equals_offline(out, offline, run_json: str, sim_json: str) -> None:
    """Assert that a lockstep recording holds the offline run's steps, and the same RMS.

    The step topics and the controller state topics (contract v1.2), field by field and
    the controller state byte for byte.
    """
    a, b = load_run(out), load_run(offline)
    assert set(a) == set(b) == set(STEP_TOPICS + CONTROLLER_STATE_TOPICS)
    compared = 0
    for topic in STEP_TOPICS + CONTROLLER_STATE_TOPICS:
        np.testing.assert_array_equal(a[topic].stamp_ns, b[topic].stamp_ns)
        for name, x in a[topic].fields.items():
            y = b[topic][name]
            assert x.shape == y.shape
            if y.size:
                scale = np.abs(y).max()
                assert np.abs(x - y).max() <= 1e-9 * max(scale, 1e-300), (topic, name)
                compared += 1
    assert compared == 22  # every non-empty field of every step and controller state topic
    _assert_same_controller_state(out, offline)
    dds, off = json.loads(run_json)['rms'], json.loads(sim_json)['rms']
    for key, value in dds.items():
        assert value == pytest.approx(off[key], rel=1e-9), key


@pytest.fixture(scope='module')
def lockstep_run(gear_hil_cli, tmp_path_factory):
    d = tmp_path_factory.mktemp('run')
    out = d / 'run'  # a rosbag2 bag folder: --out DIR/
    # Split CPUs, idle CPUs held to 0 us and logs on /rosout here (none is the default):
    # placement and logging must not change a result. Nor must a live view with two
    # clients, one of which never reads.
    port = free_port()
    client = FoxgloveClient(port)
    client.start()
    proc = gear_hil_cli('run', *ARGS, '--out', f'{out}/', '--json', '--cpu-layout', 'split',
                        '--cpu-dma-latency-us', '0', '--rosout',
                        '--domain-id', os.environ['ROS_DOMAIN_ID'], '--live', '--live-port', port)
    client.join(FRAME_TIMEOUT_S)
    return proc, out, client


def _assert_same_controller_state(out, offline):
    """Each gear's controller state (v1.2) is the same bytes in lockstep and offline."""
    a, b = read_run(out), read_run(offline)
    for topic in CONTROLLER_STATE_TOPICS:
        assert len(a[topic]) == len(b[topic]) == len(a['/clock']), topic
        order = np.argsort(a[topic].log_time_ns, kind='stable')  # arrival order in a run
        assert [a[topic].data[i] for i in order] == list(b[topic].data), topic


def test_lockstep_run_exits_clean_and_loses_nothing(lockstep_run):
    proc, out, _ = lockstep_run
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    for topic in STEP_TOPICS + CONTROLLER_STATE_TOPICS:  # the controller state: v1.2
        assert doc['counts'][topic] == 1500, topic
    assert doc['counts']['/diagnostics'] > 0
    assert _alive_with(doc['log_dir']) == []
    run = read_run(out)
    assert run.finished
    meta = run.metadata['gear_hil']
    cfg = json.loads(meta['config'])
    assert cfg['runway']['seed'] == 5 and cfg['n_steps'] == 1500 and meta['timing'] == 'lockstep'
    assert 'git_commit' in cfg and cfg['versions']['numpy'] and cfg['versions']['gear_hil']
    assert run.metadata['gear_hil.counts']['/airframe/accel'] == '1500'
    assert sorted(p.name for p in out.iterdir()) == ['metadata.yaml', 'run_0.mcap']


def test_rosout_is_recorded_when_on(lockstep_run):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores

    proc, out, _ = lockstep_run
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(out) as reader:  # rosbags' rosbag2 reader, unmodified, on the bag folder
        assert reader.ros_distro == 'jazzy'
        assert reader.message_count == sum(json.loads(proc.stdout)['counts'].values())
        (conn,) = [c for c in reader.connections if c.topic == '/rosout']
        assert conn.msgtype == 'rcl_interfaces/msg/Log'
        logs = [store.deserialize_cdr(raw, conn.msgtype) for _, _, raw in reader.messages([conn])]
    said = {(m.name, m.msg.split(';')[0]) for m in logs}
    assert ('plant_node', 'peers connected') in said, said  # logged before the step loop
    assert ('plant_node', 'progress 1000/1500') in said, said
    assert {m.name for m in logs} <= {'plant_node', 'recorder_node', 'runway_node', 'live_node',
                                      *(f'pid_{g}' for g in GEARS)}, said


def test_a_live_run_streams_every_topic_to_a_foxglove_client(lockstep_run):
    from gear_hil.bag.cdr import cdr_stamp_ns
    from gear_hil.bag.definitions import message_definition, normalize_type_name
    from gear_hil.bag.reader import read_messages
    from gear_hil.contract.topics import recorded_topics, TOPICS

    proc, out, client = lockstep_run
    assert proc.returncode == 0, proc.stderr
    assert f'gear-hil run: live view on ws://127.0.0.1:{client.port}: in Foxglove' in proc.stderr
    assert not client.is_alive() and client.error is None, repr(client.error)
    assert set(client.channels) == set(recorded_topics(state=True))
    for topic, channel in client.channels.items():
        type_name = normalize_type_name(TOPICS[topic])
        assert (channel['encoding'], channel['schemaEncoding']) == ('cdr', 'ros2msg')
        assert channel['schemaName'] == type_name
        assert channel['schema'] == message_definition(type_name)  # the recording's schema
    assert set(STEP_TOPICS) <= {topic for topic, _, _ in client.messages}
    recorded = {(m.topic, m.log_time_ns, bytes(m.data)) for m in read_messages(out)}
    for topic, log_time, data in client.messages:
        assert log_time == cdr_stamp_ns(data)  # log time: the simulation stamp
        assert (topic, log_time, data) in recorded  # the very bytes DDS carried


def test_rosbags_decodes_every_message_of_the_recording(lockstep_run):
    from rosbags.highlevel import AnyReader

    proc, out, _ = lockstep_run
    n = 0
    with AnyReader([Path(out)]) as reader:  # an independent decoder, the raw CDR of the nodes
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            n += 1
    assert n == sum(json.loads(proc.stdout)['counts'].values())


def test_a_split_run_places_the_loop_on_one_cpu_and_holds_idle_latency(lockstep_run):
    from gear_hil.base.cpus import layout, LOOP_NODES

    proc, out, _ = lockstep_run
    cpus = layout(os.sched_getaffinity(0), 'split')
    cfg = json.loads(read_run(out).metadata['gear_hil']['config'])
    assert cfg['cpu_layout'] == 'split' and cfg['cpus'] == cpus  # {} on a 1-CPU machine
    assert cfg['cpu_dma_latency_us'] == 0
    logs = Path(json.loads(proc.stdout)['log_dir'])
    for name in (*LOOP_NODES, 'runway_node', 'recorder_node'):
        if name == 'central_controller':
            continue  # a PID run: three pid_node, no central one
        text = (logs / f'{name}.log').read_text()
        if cpus:  # the node says where it runs, once
            where = cpus['loop' if name in LOOP_NODES else 'other']
            assert text.count(f'every thread on CPU {where}') == 1, name
        else:
            assert 'every thread on CPU' not in text, name
    plant = (logs / 'plant_node.log').read_text()
    assert ('idle CPUs held to a 0 us wake-up latency' in plant
            or 'cpu_dma_latency_us not applied' in plant)


def test_lockstep_equals_the_offline_simulator(gear_hil_cli, lockstep_run, tmp_path):
    proc, out, _ = lockstep_run
    assert proc.returncode == 0, proc.stderr
    offline = tmp_path / 'offline.mcap'
    sim = gear_hil_cli('simulate', *ARGS, '--out', str(offline), '--json')
    assert sim.returncode == 0, sim.stderr
    _assert_equals_offline(out, offline, proc.stdout, sim.stdout)


def test_a_bump_run_over_dds_equals_the_offline_bump(gear_hil_cli, tmp_path):
    args = ['--duration', '1.0', '--settle', '0.2', '--bump', '0.03,0.5,2.0', '--quiet']
    out, offline = tmp_path / 'bump.mcap', tmp_path / 'offline.mcap'
    proc = gear_hil_cli('run', *args, '--out', str(out), '--json',
                        '--domain-id', os.environ['ROS_DOMAIN_ID'])
    assert proc.returncode == 0, proc.stderr
    sim = gear_hil_cli('simulate', *args, '--out', str(offline), '--json')
    assert sim.returncode == 0, sim.stderr
    doc = json.loads(proc.stdout)
    bump = {'height_m': 0.03, 'length_m': 0.5, 'start_m': 2.0}
    assert doc['config']['runway_source'] == {'bump': bump}
    cfg = json.loads(read_run(out).metadata['gear_hil']['config'])
    assert cfg['runway_source'] == {'bump': bump}
    a, b = load_run(out), load_run(offline)
    for topic in STEP_TOPICS:
        # The bump is on every track, so roll is round-off: scale by the whole message.
        scale = max([np.abs(v).max() for v in b[topic].fields.values() if v.size] + [1e-300])
        for name, x in a[topic].fields.items():
            y = b[topic][name]
            assert x.shape == y.shape, (topic, name)
            if y.size:
                assert np.abs(x - y).max() <= 1e-9 * scale, (topic, name)
    # The bump reached the nose (at 18 m/s it starts at 0.11 s): a real excitation.
    assert np.abs(a['/runway/excitation']['position']).max() > 0.02
    _assert_clean_exits(doc['log_dir'], proc.stderr)


def test_a_profile_too_short_for_the_run_fails_before_any_process_starts(gear_hil_cli, tmp_path):
    csv = tmp_path / 'short.csv'
    csv.write_text('distance_m,elevation_m\n0.0,0.0\n10.0,0.01\n')
    proc = gear_hil_cli('run', '--duration', '2', '--settle', '0.5', '--profile', str(csv),
                        '--quiet', '--out', str(tmp_path / 'never.mcap'))
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and 'too short' in proc.stderr, proc.stderr
    assert 'Traceback' not in proc.stderr and not (tmp_path / 'never.mcap').exists()


def test_an_existing_recording_is_never_overwritten(gear_hil_cli, tmp_path):
    out = tmp_path / 'keep.mcap'
    out.write_bytes(b'precious')
    proc = gear_hil_cli('run', *ARGS, '--out', str(out))
    assert proc.returncode == 2 and out.read_bytes() == b'precious'
    assert proc.stderr.strip().endswith('exists; recordings are never overwritten')


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['ctrl-c', 'sigterm'])
def test_ctrl_c_leaves_no_process_and_a_valid_mcap(tmp_path, sig):
    out = tmp_path / 'interrupted.mcap'
    p = subprocess.Popen([sys.executable, '-m', 'gear_hil.cli.main', 'run', '--duration', '600',
                          '--quiet', '--out', str(out), '--domain-id',
                          os.environ['ROS_DOMAIN_ID']],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=os.environ.copy())
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 70000):
            time.sleep(0.2)
        assert out.exists(), 'the run never started recording'
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode != 0
    assert 'interrupted; every process stopped' in err
    run = read_run(out)
    assert run.finished and run.counts['/airframe/state'] > 0
    log_dir = err.rsplit('(logs: ', 1)[1].split(')')[0]
    assert _alive_with(log_dir) == []
    _assert_clean_exits(log_dir, err)


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_a_real_time_run_cut_short_by_the_timeout_fails(gear_hil_cli, tmp_path):
    out = tmp_path / 'short.mcap'
    proc = gear_hil_cli('run', '--realtime', '--rate', '500', '--duration', '60', '--timeout', '6',
                        '--quiet', '--out', str(out), '--domain-id', os.environ['ROS_DOMAIN_ID'])
    assert proc.returncode == 1
    assert 'timed out before the plant finished its steps' in proc.stderr
    log_dir = proc.stderr.rsplit('(logs: ', 1)[1].split(')')[0]
    assert _alive_with(log_dir) == []
    _assert_clean_exits(log_dir, proc.stderr)
    # Stopped mid-run, the stepping thread ends quietly: no step on a shut-down context.
    assert 'stepping failed' not in (Path(log_dir) / 'plant_node.log').read_text()
    assert read_run(out).finished


@pytest.mark.parametrize('flags, needle', [
    (['--on-controller-loss', 'ignore'], "--on-controller-loss: invalid choice: 'ignore'"),
    (['--controller-timeout', '-1'], '--controller-timeout: must be > 0'),
    (['--controller-timeout', 'soon'], "--controller-timeout: invalid float value: 'soon'"),
    (['--cpu-layout', 'spread'], "--cpu-layout: invalid choice: 'spread'"),
    (['--cpu-dma-latency-us', '-2'], '--cpu-dma-latency-us: must be >= -1, got -2'),
    (['--cpu-dma-latency-us', 'low'], "--cpu-dma-latency-us: invalid int value: 'low'"),
])
def test_bad_controller_loss_options_exit_2_with_one_line(gear_hil_cli, tmp_path, flags, needle):
    proc = gear_hil_cli('run', *ARGS, *flags, '--out', str(tmp_path / 'never.mcap'))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count('\n') == 1 and needle in proc.stderr, proc.stderr
    assert 'Traceback' not in proc.stderr and not (tmp_path / 'never.mcap').exists()


def test_controller_loss_options_reach_the_plant_parameters():
    from gear_hil.base.params import from_mapping
    from gear_hil.contract.node_params import PlantNodeParams
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.run import node_parameters

    files = node_parameters(SimConfig(), False, Path('x.mcap'), {}, {
        'controller_timeout_s': 0.5, 'on_controller_loss': 'passive',
        'emulator': {'enabled': True, 'latency_steps': 2}})
    plant = from_mapping(PlantNodeParams, files['plant_node']['ros__parameters'])
    assert plant.controller_timeout_s == 0.5 and plant.on_controller_loss == 'passive'
    assert plant.emulator.enabled and plant.emulator.latency_steps == 2
    assert plant.recorders == 1 and plant.duration_s == SimConfig().duration_s
    default = node_parameters(SimConfig(), False, Path('x.mcap'), {})
    assert default['plant_node']['ros__parameters']['on_controller_loss'] == 'fail'


@pytest.mark.parametrize('data, imu', [
    (None, True), ({'all_gears': {'skyhook_damping_n_s_per_m': 0.0}}, False)])
def test_a_law_that_needs_the_imu_turns_it_on_at_the_plant_and_the_recorder(data, imu):
    from gear_control.laws import LawSetup, load_law
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.run import node_parameters

    spec = load_law('compensated-skyhook')
    files = node_parameters(SimConfig(), False, Path('x.mcap'), {},
                            law=LawSetup(spec, spec.params(data)))
    assert files['plant_node']['ros__parameters']['publish_imu'] is imu
    assert files['recorder_node']['ros__parameters']['imu'] is imu
    pid = node_parameters(SimConfig(), False, Path('x.mcap'), {})  # the PID: nothing to pay
    assert pid['plant_node']['ros__parameters']['publish_imu'] is False
    assert pid['recorder_node']['ros__parameters']['imu'] is False


@pytest.mark.parametrize('controller', [None, 'lqr'])
def test_the_controller_state_is_on_for_every_controller_and_the_recorder_unless_told(
        controller):
    from gear_control.laws import LawSetup, load_law
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.run import controller_names, node_parameters

    law = None if controller is None else LawSetup(load_law(controller),
                                                   load_law(controller).params())
    for on in (True, False):
        kw = {} if on else {'controller_state': False}
        files = node_parameters(SimConfig(), False, Path('x.mcap'), {}, law=law, **kw)
        names = controller_names(files)
        assert len(names) == (1 if controller else 3)
        assert all(files[n]['ros__parameters']['publish_state'] is on for n in names)
        assert files['recorder_node']['ros__parameters']['controller_state'] is on


def test_a_cpu_layout_reaches_every_node_and_the_fault_relay(tmp_path):
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.faults import Scenario
    from gear_hil.stack.run import fault_node_parameters, node_parameters

    cpus = {'loop': '0', 'other': '1-3'}
    files = node_parameters(SimConfig(), False, Path('x.mcap'), {}, None, cpus)
    got = {name: f['ros__parameters']['cpu_affinity'] for name, f in files.items()}
    assert got == {'plant_node': '0', 'runway_node': '1-3', 'recorder_node': '1-3',
                   'pid_nose': '0', 'pid_left_main': '0', 'pid_right_main': '0'}
    assert files['plant_node']['ros__parameters']['cpu_dma_latency_us'] == -1  # none asked
    plain = node_parameters(SimConfig(), False, Path('x.mcap'), {})
    assert {f['ros__parameters']['cpu_affinity'] for f in plain.values()} == {''}
    scenario = Scenario.from_mapping({'faults': [{'topic': '/gear/nose/strut',
                                                  'action': 'drop', 'start_s': 0.1}]})
    relay = fault_node_parameters(scenario, False, 0.001, tmp_path, cpus)
    assert relay['ros__parameters']['cpu_affinity'] == '1-3'
    assert 'cpu_affinity' not in fault_node_parameters(scenario, False, 0.001,
                                                       tmp_path)['ros__parameters']


# ------------------------------------------------------------- DistributedRun, without DDS

#: Stands in for every node: ends at once (exit 0) if its name is in FAKE_ENDS, else waits
#: for SIGINT and exits 0. (It waits in short sleeps, not signal.pause(), which would miss
#: a SIGINT that came just before it.)
FAKE_NODE = """
import os, signal, sys, time
name = next(a.split(':=', 1)[1] for a in sys.argv if a.startswith('__node:='))
if name in os.environ.get('FAKE_ENDS', '').split(','):
    raise SystemExit(0)
if name == 'gear_hil_supervisor':  # what the supervisor node would see, line by line
    for line in filter(None, os.environ.get('FAKE_SEES', '').split(';')):
        print(line, flush=True)
        time.sleep(0.1)
    sys.stdin.read()  # it ends when its input closes
    raise SystemExit(0)
signal.signal(signal.SIGINT, lambda *a: sys.exit(0))
if name == 'live_node':  # listening; then, with FAKE_LIVE_EXIT, it fails
    print('live view on ws://127.0.0.1:8765', flush=True)
    if os.environ.get('FAKE_LIVE_EXIT'):
        raise SystemExit(int(os.environ['FAKE_LIVE_EXIT']))
while True:
    time.sleep(0.05)
"""
SIX = {'plant_node', 'runway_node', 'recorder_node', *(f'pid_{g}' for g in GEARS)}


@pytest.fixture
def fake_run(tmp_path, monkeypatch):
    """Build DistributedRuns whose processes are FAKE_NODE (no rclpy, no DDS)."""
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack import run as run_module

    (tmp_path / 'fake_node.py').write_text(FAKE_NODE)
    monkeypatch.setenv('PYTHONPATH', os.pathsep.join(
        [str(tmp_path), *filter(None, [os.environ.get('PYTHONPATH')])]))
    monkeypatch.setattr(run_module, 'MODULES', {k: 'fake_node' for k in run_module.MODULES})

    def build(ends=(), **kw):
        monkeypatch.setenv('FAKE_ENDS', ','.join(ends))
        return run_module.DistributedRun(SimConfig(), tmp_path / 'r.mcap',
                                         domain_id=int(os.environ['ROS_DOMAIN_ID']), **kw)
    return build


def _all_stopped(run) -> None:
    assert {c.name for c in run.children} == SIX == set(run.outcome.exit_codes)
    assert all(c.poll() is not None for c in run.children)
    assert _alive_with(str(run.log_dir)) == []


def test_an_exception_in_a_run_stops_every_child_and_goes_on(fake_run):
    run = fake_run()
    with pytest.raises(RuntimeError, match='boom'):
        with run:
            assert run.poll()                     # all six running
            raise RuntimeError('boom')
    _all_stopped(run)
    assert not run.outcome.interrupted and not run.outcome.ok
    assert not run.poll() and run.stop() is run.outcome  # stopped for good, once


def test_ctrl_c_in_a_run_stops_every_child_and_the_outcome_says_interrupted(fake_run):
    with fake_run() as run:
        raise KeyboardInterrupt
    _all_stopped(run)
    assert run.outcome.interrupted and not run.outcome.ok
    assert not run.outcome.plant_finished and not run.outcome.timed_out


def test_a_run_is_over_once_the_plant_ran_every_step(fake_run):
    with fake_run(ends=('plant_node', 'recorder_node')) as run:
        run.wait()
    _all_stopped(run)
    outcome = run.outcome
    assert outcome.plant_finished and not outcome.timed_out and not outcome.interrupted
    assert outcome.exit_codes['plant_node'] == outcome.exit_codes['recorder_node'] == 0
    assert outcome.events == [] and outcome.recordings == [run.out_path]
    assert outcome.lost  # the stand-ins recorded nothing


def test_a_run_past_its_time_limit_is_over_and_timed_out(fake_run):
    run = fake_run(timeout_s=0.0)
    with pytest.raises(RuntimeError, match='before start'):
        run.poll()
    with run:
        assert not run.poll() and run.timed_out
        with pytest.raises(RuntimeError, match='starts once'):
            run.start()
    _all_stopped(run)
    assert run.outcome.timed_out and not run.outcome.plant_finished


def test_a_live_view_starts_first_and_its_failure_fails_nothing(fake_run, monkeypatch):
    monkeypatch.setenv('FAKE_LIVE_EXIT', '3')  # live_node fails once it listens
    with fake_run(ends=('plant_node', 'recorder_node'), live=('127.0.0.1', 8765)) as run:
        run.wait()
    assert run.children[0].name == 'live_node' and run.live is run.children[0]
    outcome = run.outcome
    assert outcome.plant_finished and outcome.live_exit == 3
    assert set(outcome.exit_codes) == SIX and not any(outcome.exit_codes.values())
    assert outcome.events == [] and outcome.failures() == []
    assert all(c.poll() is not None for c in run.children)


@pytest.mark.ros
def test_a_live_view_that_cannot_start_stops_the_run_before_the_plant_starts(
        fake_run, monkeypatch):
    from gear_hil.base.errors import GearHilError
    from gear_hil.stack import run as run_module

    monkeypatch.setitem(run_module.MODULES, 'live_node', 'gear_hil.nodes.live')  # the real one
    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        port = busy.getsockname()[1]
        run = fake_run(live=('127.0.0.1', port))
        with pytest.raises(GearHilError, match=f'live_node exited with code 2: invalid parameter '
                           f'port: cannot listen on 127.0.0.1:{port}: Address already in use'):
            with run:
                pass
    assert run.children[0].name == 'live_node'
    assert 'plant_node' not in {c.name for c in run.children}
    assert all(c.poll() is not None for c in run.children)


def test_the_rig_side_runs_the_plant_and_the_runway_and_ends_with_the_plant(fake_run):
    with fake_run(ends=('plant_node',), part='rig') as run:
        assert run.order == ['runway_node', 'plant_node']
        run.wait()
    assert {c.name for c in run.children} == {'runway_node', 'plant_node'}
    assert _alive_with(str(run.log_dir)) == []
    outcome = run.outcome  # no recording here: the controller PC checks it
    assert outcome.ok and outcome.plant_finished and not outcome.lost and not outcome.counts


def test_the_controllers_side_ends_once_the_recorder_holds_every_step(fake_run):
    with fake_run(ends=('recorder_node',), part='controllers') as run:
        assert run.order == ['recorder_node', *(f'pid_{g}' for g in GEARS)]
        run.wait()
    # and the supervisor node, which watches the plant on the other machine
    assert {c.name for c in run.children} == {'recorder_node', 'supervisor',
                                              *(f'pid_{g}' for g in GEARS)}
    assert _alive_with(str(run.log_dir)) == []
    assert run.outcome.plant_finished and not run.outcome.timed_out
    assert run.params['recorder_node']['ros__parameters']['expected_steps'] == 30000
    assert run.outcome.lost  # the stand-ins recorded nothing


def test_the_plant_gone_mid_run_ends_the_controllers_side(fake_run, monkeypatch):
    # The recorder and the plant read /diagnostics; then the plant leaves at step 1 and
    # no /clock comes for PLANT_LOSS_GRACE_S.
    monkeypatch.setenv('FAKE_SEES', 'matched 1;clock 0;matched 2;clock 1000000;matched 1')
    with fake_run(part='controllers') as run:
        run.wait()
    assert not run.outcome.ok and not run.outcome.plant_finished
    assert not run.outcome.timed_out
    assert [(e.name, e.kind, e.t_s) for e in run.outcome.events] == [
        ('plant_node', 'left', 0.001)]
    assert run.outcome.failures() == [
        'gear-hil run: plant_node on the rig side left the run at t = 0.001 s, before its '
        'last step (log: on the rig PC)']


def test_a_controller_that_fails_ends_the_controllers_side(fake_run):
    with fake_run(part='controllers') as run:
        run.current['pid_nose'].kill()
        run.wait()
    assert not run.outcome.ok and not run.outcome.plant_finished
    assert [(e.name, e.kind) for e in run.outcome.events] == [('pid_nose', 'exited')]


def test_a_side_takes_a_domain_and_no_scenario():
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.run import DistributedRun, part_nodes

    with pytest.raises(ValueError, match='takes a domain id'):
        DistributedRun(SimConfig(), Path('r.mcap'), part='rig')
    with pytest.raises(ValueError, match='must be one of rig, controllers'):
        part_nodes({}, 'plant')
    params = {'pid_nose': 1, 'fault_node': 1}
    assert part_nodes(params, None) == ['recorder_node', 'runway_node', 'pid_nose',
                                        'fault_node', 'plant_node']


def test_a_failed_start_stops_what_it_had_started(fake_run, monkeypatch):
    from gear_hil.stack.run import DistributedRun

    started = DistributedRun._start

    def no_plant(self, name, cmd, pipes=False):
        if name == 'plant_node':
            raise OSError('no plant')
        return started(self, name, cmd, pipes)

    monkeypatch.setattr(DistributedRun, '_start', no_plant)
    run = fake_run()
    with pytest.raises(OSError, match='no plant'):
        with run:
            pass
    assert {c.name for c in run.children} == SIX - {'plant_node'}
    assert all(c.poll() is not None for c in run.children)
    assert run.outcome is not None and _alive_with(str(run.log_dir)) == []


# --------------------------------------------------------------------------- fault scenarios

def test_a_bad_scenario_exits_2_before_any_process_starts(gear_hil_cli, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('faults:\n  - {node: pid_nose, action: explode, at_s: 1.0}\n')
    proc = gear_hil_cli('run', *ARGS, '--scenario', str(bad),
                        '--out', str(tmp_path / 'never.mcap'))
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and 'faults[0].action' in proc.stderr, proc.stderr
    assert 'Traceback' not in proc.stderr and not (tmp_path / 'never.mcap').exists()
    proc = gear_hil_cli('run', *ARGS, '--scenario', str(tmp_path / 'missing.yaml'),
                        '--out', str(tmp_path / 'never.mcap'))
    assert proc.returncode == 2 and 'cannot read scenario' in proc.stderr
    assert not (tmp_path / 'never.mcap').exists()
    late = tmp_path / 'late.yaml'  # a node fault the run would never reach
    late.write_text('faults:\n  - {node: pid_nose, action: kill, at_s: 1000.0}\n')
    proc = gear_hil_cli('run', *ARGS, '--scenario', str(late),
                        '--out', str(tmp_path / 'never.mcap'))
    assert proc.returncode == 2 and "is after the run's last step (1.499 s)" in proc.stderr
    assert not (tmp_path / 'never.mcap').exists()


def test_failures_say_which_process_failed_and_how(tmp_path):
    from gear_hil.stack.run import RunOutcome
    from gear_hil.stack.supervision import ProcessEvent

    (tmp_path / 'plant_node.log').write_text('[ERROR] [1.0] [plant_node]: no valve command\n')
    outcome = RunOutcome(tmp_path / 'r.mcap', {'pid_nose': 0, 'plant_node': 1, 'runway_node': 0,
                                               'pid_left_main': -9},
                         {}, 10, tmp_path, events=[
                             ProcessEvent('pid_nose', 'killed', 4.0, -9),
                             ProcessEvent('pid_nose', 'restarted', 5.0),
                             ProcessEvent('pid_left_main', 'exited', 6.5, -9)])
    lines = outcome.failures()
    assert lines[0].startswith('gear-hil run: pid_nose was killed (SIGKILL) at t = 4.000 s by '
                               'the scenario; restarted at t = 5.000 s (log: ')
    assert lines[1].startswith('gear-hil run: pid_left_main was killed by signal SIGKILL at '
                               't = 6.500 s')
    assert lines[2].startswith('gear-hil run: plant_node exited with code 1: no valve command')
    assert len(lines) == 3 and not outcome.ok


def _diagnostics(run):
    """(stamp s, name, level, message) of every /diagnostics status of a recording."""
    out = []
    for m in run.decode('/diagnostics'):
        for s in m.status:
            out.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, s.name,
                        s.level[0] if isinstance(s.level, bytes) else s.level, s.message))
    return out


def _real_time_scenario(gear_hil_cli, tmp_path, name, faults, duration_s):
    """Run ``gear-hil run --realtime`` at 500 Hz with node ``faults`` (kill/restart)."""
    scenario = tmp_path / f'{name}.yaml'
    scenario.write_text('faults:\n' + ''.join(
        f'  - {{node: {node}, action: {action}, at_s: {at_s}}}\n'
        for node, action, at_s in faults))
    out = tmp_path / f'{name}.mcap'
    proc = gear_hil_cli('run', '--realtime', '--rate', '500', '--duration', str(duration_s),
                        '--settle', '0.5', '--quiet', '--scenario', str(scenario),
                        '--out', str(out), '--domain-id', os.environ['ROS_DOMAIN_ID'])
    return proc, out


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_real_time_a_killed_plant_is_reported_by_the_controllers(gear_hil_cli, tmp_path):
    """The three controllers run on, go to the safe position and say so (their logs).

    The logs, not the recording or a live watcher: the nice-10 recorder was once a second
    behind at the kill, and the run ends 2 s after it (PLANT_LOSS_GRACE_S); a watcher
    matched late would miss a volatile status.
    """
    proc, out = _real_time_scenario(gear_hil_cli, tmp_path, 'plant',
                                    [('plant_node', 'kill', 1.0)], 3)
    err = proc.stderr
    assert proc.returncode == 1, err
    killed = re.search(r'gear-hil run: plant_node was killed \(SIGKILL\) at t = ([0-9.]+) s',
                       err)
    assert killed and float(killed.group(1)) >= 1.0, err
    assert 'timed out' not in err, err            # said only when the run timed out
    assert read_run(out).counts['/clock'] > 0     # and it was recorded up to the kill
    log_dir = Path(err.rsplit('(log: ', 1)[1].split(')')[0]).parent
    for g in GEARS:
        log = (log_dir / f'pid_{g}.log').read_text()
        assert 'stale: no strut sample' in log and 'commanding the safe position' in log, g


def _real_time_scenario_until(ros, tmp_path, name, faults, done):
    """Run node ``faults`` in real time until the stack reports ``done``, then stop it.

    How long a restarted process takes to load is the machine's, not the test's: it gets
    what the real-time stack (SCHED_FIFO where allowed) leaves of the CPUs. A restarted
    recorder took from 4 s to 25 s to import on the quiet 2-core machine at 500 Hz, and
    about 115 s with its load average at 22, where a fixed 13 s run had left it 10.6 s.
    So the run's length is an upper bound only (300 s at :data:`FAULT_RATE_HZ`), and it
    is stopped like Ctrl-C (SIGINT, by pid) once ``done(statuses)`` holds. ``statuses``
    are (stamp s, name, level, message, values) of every /diagnostics status seen so far,
    in arrival order, and are returned too. (The watcher is a /diagnostics reader too,
    so the supervisor may count it as the recorder it waits for: these tests take the
    statuses from the watcher, not from the recording.)
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    scenario = tmp_path / f'{name}.yaml'
    scenario.write_text('faults:\n' + ''.join(
        f'  - {{node: {node}, action: {action}, at_s: {at_s}}}\n'
        for node, action, at_s in faults))
    out = tmp_path / f'{name}.mcap'
    seen = []

    def on_diagnostics(msg):
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        seen.extend((t, s.name, s.level[0] if isinstance(s.level, bytes) else s.level,
                     s.message, {kv.key: kv.value for kv in s.values}) for s in msg.status)
    ros.peer('test_watcher').create_subscription(
        DiagnosticArray, '/diagnostics', on_diagnostics,
        QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))  # none dropped
    p = subprocess.Popen([sys.executable, '-m', 'gear_hil.cli.main', 'run', '--realtime',
                          '--rate', str(FAULT_RATE_HZ), '--duration', '300', '--settle', '0.5',
                          '--quiet', '--scenario', str(scenario), '--out', str(out),
                          '--domain-id', os.environ['ROS_DOMAIN_ID']],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # Bounded by the run itself: its plant ends after 300 s of steps if nothing came.
        ended = ros.spin_until(lambda: p.poll() is not None or done(seen), timeout_s=1200)
        reached = done(seen)
        if reached or not ended:  # like Ctrl-C, by pid: every process stopped, files finished
            p.send_signal(signal.SIGINT)
        # Its stop is bounded (each child SIGKILLed after a grace): SIGKILLing gear-hil run
        # itself would orphan its children.
        stdout, stderr = p.communicate(timeout=900)
    finally:
        if p.poll() is None:  # an error above: stop it as Ctrl-C would, SIGKILL only last
            p.send_signal(signal.SIGINT)
            try:
                p.communicate(timeout=300)
            except subprocess.TimeoutExpired:
                p.kill()
                p.communicate()
    said = [s for s in seen if s[1] == SUPERVISOR] + [
        s for s in seen if s[1] == 'recorder_node: recording'][-3:]
    assert reached, f'the run ended before the stack reported it (seen: {said}):\n{stderr}'
    return subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr), out, seen


#: The rate of the node-fault runs, Hz. Kills and restarts do not depend on it; at a lower
#: rate the stack leaves a restarted process more of the CPUs to load with.
FAULT_RATE_HZ = 100
#: Steps the restarted processes must be seen through (one second of the run).
REJOINED_STEPS = FAULT_RATE_HZ


def _killed_and_restarted(err, node):
    """Return the simulation times at which ``node`` was killed and restarted (its line).

    A fault lands at the first time the supervisor sees at or after its ``at_s``: late by
    its period and the run loop's, more on a loaded machine.
    """
    m = re.search(rf'gear-hil run: {node} was killed \(SIGKILL\) at t = ([0-9.]+) s by the '
                  r'scenario; restarted at t = ([0-9.]+) s', err)
    assert m, err
    return float(m.group(1)), float(m.group(2))


def _status(statuses, name, prefix):
    """Return the first status of ``name`` whose message starts with ``prefix``, or None."""
    return next((s for s in statuses if s[1] == name and s[3].startswith(prefix)), None)


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_real_time_a_restarted_plant_and_runway_rejoin(ros, tmp_path):
    def runway_back(statuses):
        """Say whether the restarted runway sent REJOINED_STEPS samples, and they are held.

        A runway status stamped after the restart is the new runway's (the old one was
        dead by then); the recorder's count past the restart grows by what came after.
        """
        restart = _status(statuses, SUPERVISOR, 'runway_node restarted')
        if restart is None:
            return False
        after = [s for s in statuses if s[0] >= float(restart[4]['t_s'])]
        sent = [int(v['published_up_to_step']) for _, name, _, msg, v in after
                if name == 'runway_node: excitation' and msg == 'running']
        held = [int(v['/runway/excitation']) for _, name, _, msg, v in after
                if name == 'recorder_node: recording' and msg == 'recording']
        return (len(sent) > 1 and sent[-1] >= sent[0] + REJOINED_STEPS
                and len(held) > 1 and held[-1] >= held[0] + REJOINED_STEPS)

    # The runway publishes lookahead_steps (200) ahead of /clock, 2 s at 100 Hz: restarted
    # 3 s after its kill, every sample stamped after the restart is the new runway's, and
    # the plant runs short of runway before it (held, below).
    proc, out, seen = _real_time_scenario_until(ros, tmp_path, 'master', [
        ('plant_node', 'kill', 1.0), ('plant_node', 'restart', 1.5),
        ('runway_node', 'kill', 5.0), ('runway_node', 'restart', 8.0)], runway_back)
    err = proc.stderr
    assert proc.returncode == 1, err
    assert 'interrupted; every process stopped' in err, err
    plant_killed, plant_restarted = _killed_and_restarted(err, 'plant_node')
    runway_killed, runway_restarted = _killed_and_restarted(err, 'runway_node')
    assert 1.0 <= plant_killed <= plant_restarted and 1.5 <= plant_restarted, err
    assert 5.0 <= runway_killed <= runway_restarted and 8.0 <= runway_restarted, err
    run = read_run(out)
    clock = run['/clock'].log_time_ns * 1e-9
    # The restarted plant continued the timeline (no step twice) past the runway's restart,
    # with the controllers answering it...
    assert clock.max() > runway_restarted and np.all(np.diff(clock) > 0)
    valve = run['/gear/left_main/valve_cmd'].log_time_ns * 1e-9
    assert (valve > plant_restarted).sum() >= REJOINED_STEPS, valve
    # ... and the restarted runway publishing again (however long it took to load).
    # Meanwhile the plant held the last sample and counted the steps without one on
    # /diagnostics.
    runway = run['/runway/excitation'].log_time_ns * 1e-9
    assert (runway >= runway_restarted).sum() >= REJOINED_STEPS, runway
    held = [float(v['stale_runway_steps']) for _, name, _, _, v in seen
            if name == 'plant_node: step loop' and 'stale_runway_steps' in v]
    assert held and max(held) > 0, held


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_real_time_kills_and_restarts_a_pid_and_the_recorder(ros, tmp_path):
    from gear_hil.bag.recover import recover

    def rejoined(statuses):
        """Say whether the restarted recorder holds REJOINED_STEPS steps, two pids' answers.

        gear-hil run reports the recorder's restart once the new recorder records; every
        recorder status after that one is the new recorder's. One of the pids is the
        restarted pid_nose.
        """
        restart = _status(statuses, SUPERVISOR, 'recorder_node restarted')
        return restart is not None and any(
            name == 'recorder_node: recording' and msg == 'recording' and min(
                int(v[t]) for t in ('/clock', '/gear/nose/valve_cmd',
                                    '/gear/left_main/valve_cmd')) >= REJOINED_STEPS
            for _, name, _, msg, v in statuses[statuses.index(restart):])

    proc, out, seen = _real_time_scenario_until(ros, tmp_path, 'rt', [
        ('pid_nose', 'kill', 1.0), ('pid_nose', 'restart', 1.5),
        ('recorder_node', 'kill', 2.0), ('recorder_node', 'restart', 2.4)], rejoined)
    err = proc.stderr
    # Non-zero, and it says which process failed and how.
    assert proc.returncode == 1, err
    nose_killed, nose_restarted = _killed_and_restarted(err, 'pid_nose')
    recorder_killed, recorder_restarted = _killed_and_restarted(err, 'recorder_node')
    assert 1.0 <= nose_killed <= nose_restarted and 1.5 <= nose_restarted, err
    assert 2.0 <= recorder_killed <= recorder_restarted and 2.4 <= recorder_restarted, err
    assert 'not recording yet' not in err, err    # it was: the run was stopped after that
    second = tmp_path / 'rt-2.mcap'
    assert f'the run is in {out}, {second}' in err, err
    log_dir = err.rsplit('(log: ', 1)[1].split(')')[0].rsplit('/', 1)[0]
    assert _alive_with(log_dir) == []
    # Every child had the run's Fast DDS profile; the two restarts ids of their own.
    profiles = sorted(p.name for p in Path(log_dir).glob('fastdds*.xml'))
    assert profiles == ['fastdds-20.xml', 'fastdds-21.xml', 'fastdds.xml'], profiles
    # Stopped once both had rejoined, like Ctrl-C. The others kept running, and the loss is
    # reported on /diagnostics.
    assert 'interrupted; every process stopped' in err, err
    killed = _status(seen, SUPERVISOR, 'pid_nose was killed (SIGKILL) at t = ')
    assert killed is not None and killed[2] == 1, killed  # WARN: the scenario asked for it
    # The plant's log, not a live status: its /diagnostics writer may match the test's
    # watcher only after the kill (volatile statuses).
    held = [float(t) for t in re.findall(
        r'gear nose at the safe position from step \d+ \(t = ([0-9.]+) s\): stale valve command',
        (Path(log_dir) / 'plant_node.log').read_text())]
    assert any(t >= nose_killed for t in held), held
    # The killed recorder's file holds every chunk it had closed: at least what its last
    # status seen said it held (it runs at nice 10 and may be seconds behind, so how far
    # the file reaches depends on the machine's load).
    first = read_run(out)
    assert not first.finished                  # its recorder was SIGKILLed
    said = [v for t, name, _, msg, v in seen
            if name == 'recorder_node: recording' and msg == 'recording' and t < recorder_killed]
    for topic in STEP_TOPICS:
        assert first.counts[topic] >= max([int(v[topic]) for v in said] + [0]), topic
    # The cut file is recovered to a complete one; the restarted recorder wrote a new file
    # that says what happened before it.
    fixed = recover(out, tmp_path / 'fixed.mcap')
    assert read_run(fixed.out_path).finished and fixed.counts == first.counts
    cfg = json.loads(first.metadata['gear_hil']['config'])
    assert cfg['scenario']['faults'][0] == {'node': 'pid_nose', 'action': 'kill', 'at_s': 1.0}
    later = read_run(second)
    assert later.finished
    # Both restarted processes rejoined (however long they took to load): the new recorder
    # holds the plant's steps, the other pids' and the restarted pid_nose's answers.
    assert later.counts['/clock'] >= REJOINED_STEPS
    assert later.counts['/gear/left_main/valve_cmd'] >= REJOINED_STEPS
    nose = later['/gear/nose/valve_cmd'].log_time_ns * 1e-9
    assert nose.size >= REJOINED_STEPS and nose.min() > nose_restarted, nose
    story = json.loads(later.metadata['gear_hil']['config'])['recording']
    assert story['segment'] == 2 and story['previous'] == [str(out)]
    assert [(e['node'], e['event']) for e in story['events']] == [
        ('pid_nose', 'killed'), ('pid_nose', 'restarted'), ('recorder_node', 'killed')]


def test_lockstep_a_killed_central_controller_silences_every_gear(gear_hil_cli, tmp_path):
    # A centralised law is one process: the scenario kills it by its name, and the plant
    # (--on-controller-loss fail) ends the run naming the three silent gears.
    scenario = tmp_path / 'kill.yaml'
    scenario.write_text('faults:\n  - {node: central_controller, action: kill, at_s: 0.5}\n')
    out = tmp_path / 'central.mcap'
    proc = gear_hil_cli('run', '--duration', '1.5', '--settle', '0.2', '--quiet', '--scenario',
                        str(scenario), '--controller', 'lqr', '--controller-timeout', '1',
                        '--out', str(out), '--domain-id', os.environ['ROS_DOMAIN_ID'])
    err = proc.stderr
    assert proc.returncode == 1, err
    killed_at = float(err.split('central_controller was killed (SIGKILL) at t = ')[1]
                      .split(' s')[0])
    assert 0.5 <= killed_at < 1.0, err
    assert 'gear-hil run: plant_node exited with code 1 at t = ' in err, err
    # The node publishes the three commands of a step one after another: a SIGKILL between
    # two of them leaves only the later gears silent, always the last one, right_main.
    silent = re.search(r'no valve command from [a-z_]+ for gears? ([a-z_, ]+) at step', err)
    gears = set(silent.group(1).split(', ')) if silent else set()
    assert 'right_main' in gears <= {'nose', 'left_main', 'right_main'}, err
    run = read_run(out)
    assert run.finished and run.counts['/airframe/state'] < 1500


@pytest.mark.parametrize('loss', ['fail', 'passive'])
def test_lockstep_a_killed_pid_ends_the_run_or_its_gear_goes_passive(gear_hil_cli, tmp_path, loss):
    scenario = tmp_path / 'kill.yaml'
    scenario.write_text('faults:\n  - {node: pid_nose, action: kill, at_s: 0.5}\n')
    out = tmp_path / f'{loss}.mcap'
    proc = gear_hil_cli('run', '--duration', '1.5', '--settle', '0.2', '--quiet', '--scenario',
                        str(scenario), '--controller-timeout', '1', '--on-controller-loss', loss,
                        '--out', str(out), '--domain-id', os.environ['ROS_DOMAIN_ID'])
    err = proc.stderr
    assert proc.returncode == 1, err
    # Lockstep runs faster than the wall clock: the kill lands when the supervisor has seen
    # t >= 0.5 s, some steps later (measured up to 0.6 s with the whole suite running).
    killed_at = float(err.split('pid_nose was killed (SIGKILL) at t = ')[1].split(' s')[0])
    assert 0.5 <= killed_at < 1.0, err
    run = read_run(out)
    assert run.finished
    if loss == 'fail':
        assert 'gear-hil run: plant_node exited with code 1 at t = ' in err, err
        # The silent nose is named. The SIGKILL may stall the plant's shared-memory port
        # for about a second, and with it the other gears' commands: then they are named
        # too (docs/faults.md, "Shared memory and SIGKILL").
        silent = re.search(r'no valve command from pid for gears? ([a-z_, ]+) at step', err)
        assert silent and 'nose' in silent.group(1).split(', '), err
        assert run.counts['/airframe/state'] < 1500
    else:
        assert 'plant_node' not in err, err      # the plant ran every step
        assert run.counts['/airframe/state'] == 1500
        assert run.counts['/gear/nose/valve_cmd'] < 1500 == run.counts[
            '/gear/left_main/valve_cmd']


@pytest.mark.realtime  # timing matters: make test runs it alone
@pytest.mark.parametrize('controller, faults', [
    # a law that reads the airframe IMU (contract v1.1): NaN on its IMU topic, and on another
    # gear's strut, each a bad sample of that gear's pid_node
    ('compensated-skyhook', [('/gear/nose/imu', 'linear_acceleration', 0.5, 1.0,
                              'pid_nose: safety'),
                             ('/gear/left_main/strut', 'position', 1.2, 1.6,
                              'pid_left_main: safety')]),
    # centralised: the faulted gear's safety layer in the one central node reacts
    ('lqr', [('/gear/nose/strut', 'position', 0.5, 1.0, 'central_controller: nose safety')]),
])
def test_topic_faults_run_through_fault_node_and_the_reactions_are_recorded(
        gear_hil_cli, tmp_path, controller, faults):
    scenario = tmp_path / 'nan.yaml'
    scenario.write_text('faults:\n' + ''.join(
        f'  - {{topic: {topic}, action: corrupt, start_s: {t0}, end_s: {t1}, field: {field}, '
        'value: nan}\n' for topic, field, t0, t1, _ in faults))
    out = tmp_path / 'nan.mcap'
    proc = gear_hil_cli('run', '--realtime', '--rate', '500', '--duration', '2', '--settle', '0.2',
                        '--quiet', '--scenario', str(scenario), '--out', str(out), '--json',
                        '--controller', controller, '--domain-id', os.environ['ROS_DOMAIN_ID'])
    assert proc.returncode == 0, proc.stderr      # no process failed: the faults are expected
    doc = json.loads(proc.stdout)
    assert _alive_with(doc['log_dir']) == [] and doc['events'] == []
    assert (Path(doc['log_dir']) / 'fault_node.log').exists()
    run = read_run(out)
    cfg = json.loads(run.metadata['gear_hil']['config'])
    assert [f['action'] for f in cfg['scenario']['faults']] == ['corrupt'] * len(faults)
    diags = _diagnostics(run)
    for topic, field, t0, t1, status in faults:
        assert any(name == 'fault_node: fault injection' and f'corrupt {topic} started' in msg
                   for _, name, _, msg in diags), diags
        assert any(name == status and level == 2 for _, name, level, _ in diags), diags
        # The recorder holds the stream the controller saw: NaN inside the window only.
        stamps = run[topic].log_time_ns * 1e-9
        values = np.array([m.linear_acceleration.z if field == 'linear_acceleration'
                           else m.position[0] for m in run.decode(topic)])
        inside = (stamps >= t0) & (stamps < t1)
        assert inside.any() and np.isnan(values[inside]).all(), topic
        assert np.isfinite(values[~inside]).all(), topic


@pytest.mark.parametrize('controller, law_params', [
    ('soft_strut:SoftStrut', None),  # the user's law of docs/controllers.md, as written
    ('compensated-skyhook', 'all_gears:\n  skyhook_damping_n_s_per_m: 0.0\n'),  # no IMU
    ('compensated-skyhook', None),  # the defaults: the airframe IMU, contract v1.1
    ('lqr', None),  # centralised: one central_controller_node for the three gears
])
def test_a_law_in_lockstep_equals_the_same_law_offline(gear_hil_cli, tmp_path, users_law,
                                                       controller, law_params):
    args = [*ARGS, '--controller', controller]
    if law_params is not None:
        (tmp_path / 'law.yaml').write_text(law_params)
        args += ['--controller-params', str(tmp_path / 'law.yaml')]
    env = {'PYTHONPATH': os.pathsep.join([str(users_law), os.environ.get('PYTHONPATH', '')])}
    out, offline = tmp_path / 'run.mcap', tmp_path / 'offline.mcap'
    proc = gear_hil_cli('run', *args, '--out', str(out), '--json',
                        '--domain-id', os.environ['ROS_DOMAIN_ID'], env=env)
    assert proc.returncode == 0, proc.stderr
    sim = gear_hil_cli('simulate', *args, '--out', str(offline), '--json', env=env)
    assert sim.returncode == 0, sim.stderr
    doc, off = json.loads(proc.stdout), json.loads(sim.stdout)
    assert doc['config']['law'] == off['config']['law'] == controller
    assert doc['config']['law_params'] == off['config']['law_params']
    cfg = json.loads(read_run(out).metadata['gear_hil']['config'])
    assert cfg['law'] == controller and cfg['law_params'] == off['config']['law_params']
    a, b = load_run(out), load_run(offline)
    imu = controller == 'compensated-skyhook' and law_params is None
    _assert_same_controller_state(out, offline)
    for topic in STEP_TOPICS + (IMU_TOPICS if imu else ()):
        np.testing.assert_array_equal(a[topic].stamp_ns, b[topic].stamp_ns)
        for name, x in a[topic].fields.items():
            y = b[topic][name]
            if y.size:
                assert np.abs(x - y).max() <= 1e-9 * max(np.abs(y).max(), 1e-300), (topic, name)
    valve = a['/gear/left_main/valve_cmd']['position']
    assert np.abs(valve).max() > 1e-5  # the law acted
    n = len(a['/clock'].stamp_ns)
    # The IMU is published only for a law that needs it, one sample per step stamped as the
    # strut sample; its z is specific force (a + g), about +g.
    assert [len(a[t].stamp_ns) if t in a else 0 for t in IMU_TOPICS] == [n if imu else 0] * 3
    if imu:
        z = a['/gear/nose/imu']['linear_acceleration'][:, 2]
        assert abs(np.mean(z) - 9.80665) < 0.5 and np.std(z) > 0.01
        np.testing.assert_array_equal(a['/gear/nose/imu'].stamp_ns,
                                      a['/gear/nose/strut'].stamp_ns)
    assert doc['stability'] == off['stability']  # checked before the run, as offline
    assert doc['stability']['checked'] is (controller in ('compensated-skyhook', 'lqr'))
    logs = {p.stem for p in Path(doc['log_dir']).glob('*.log')}
    want = {'central_controller'} if controller == 'lqr' else {f'pid_{g}' for g in GEARS}
    assert logs & ({'central_controller'} | {f'pid_{g}' for g in GEARS}) == want
    _assert_clean_exits(doc['log_dir'], proc.stderr)


# Two hosts: the rig PC and the controller PC, as two network namespaces on this machine
# joined by a veth pair (docs/security.md, "Running across machines").
ROOT = Path(__file__).resolve().parents[3]
TWO_HOSTS_ARGS = ['--duration', '0.5', '--settle', '0.2', '--seed', '5', '--grade', 'C',
                  '--quiet']


def _ip(*args: str) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(['ip', *args], capture_output=True, text=True, timeout=30)
    except OSError as exc:  # no iproute2
        return subprocess.CompletedProcess(['ip', *args], 127, '', str(exc))


def _veth_rx_bytes(ns: str, veth: str) -> int:
    proc = _ip('netns', 'exec', ns, 'cat', f'/sys/class/net/{veth}/statistics/rx_bytes')
    assert proc.returncode == 0, proc.stderr
    return int(proc.stdout)


@pytest.fixture(scope='module')
def two_hosts():
    """Yield the two namespaces, their veth ends and addresses; delete them after.

    Names carry this session's pid (several sessions may run side by side); the /30 exists
    only inside the two namespaces, so it clashes with no network of the machine.
    """
    pid = os.getpid()
    hosts = {'rig': {'ns': f'gear-hil-{pid}-rig', 'veth': f'ghr{pid}',
                     'addr': f'10.213.{pid % 250}.1'},
             'controllers': {'ns': f'gear-hil-{pid}-ctl', 'veth': f'ghc{pid}',
                             'addr': f'10.213.{pid % 250}.2'}}
    rig, ctl = hosts['rig'], hosts['controllers']
    steps = [('netns', 'add', rig['ns']), ('netns', 'add', ctl['ns']),
             ('link', 'add', rig['veth'], 'type', 'veth', 'peer', 'name', ctl['veth'])]
    for host in hosts.values():
        steps += [('link', 'set', host['veth'], 'netns', host['ns']),
                  ('-n', host['ns'], 'addr', 'add', host['addr'] + '/30', 'dev', host['veth']),
                  ('-n', host['ns'], 'link', 'set', 'lo', 'up'),
                  ('-n', host['ns'], 'link', 'set', host['veth'], 'up'),
                  ('netns', 'exec', host['ns'], sys.executable, '-c', '')]  # can run in it
    try:
        for step in steps:
            proc = _ip(*step)
            if proc.returncode != 0:
                pytest.skip(f'two hosts need network namespaces (root, CAP_NET_ADMIN): '
                            f'ip {" ".join(step)}: {proc.stderr.strip()}')
        yield hosts
    finally:
        for host in hosts.values():
            # Anything still running in it (a side's children live in sessions of their own),
            # by pid; then deleting the namespace deletes the veth end in it.
            for pid_text in _ip('netns', 'pids', host['ns']).stdout.split():
                try:
                    os.kill(int(pid_text), signal.SIGKILL)
                except ProcessLookupError:
                    pass
            _ip('netns', 'del', host['ns'])
        _ip('link', 'del', rig['veth'])  # still here if the set-up stopped before moving it


def _run_two_hosts(hosts, tmp_path, extra, env_of):
    """Run ``gear-hil run --part rig`` and ``--part controllers`` in their namespaces.

    Return (rig's, controllers' CompletedProcess, recording, bytes each side's veth received).
    Each side is stopped by its pid if it overruns (SIGINT: it stops its own children).
    """
    out = tmp_path / 'two_hosts.mcap'
    cli = [sys.executable, '-m', 'gear_hil.cli.main', 'run', *TWO_HOSTS_ARGS, *extra, '--json',
           '--domain-id', os.environ['ROS_DOMAIN_ID'], '--timeout', '120']
    before = {part: _veth_rx_bytes(h['ns'], h['veth']) for part, h in hosts.items()}
    procs = {}
    try:
        for part, more in (('rig', []), ('controllers', ['--out', str(out)])):
            other = hosts['controllers' if part == 'rig' else 'rig']['addr']
            procs[part] = subprocess.Popen(
                ['ip', 'netns', 'exec', hosts[part]['ns'], *cli, '--part', part, *more],
                cwd=ROOT, stdout=subprocess.PIPE,
                stderr=subprocess.PIPE, text=True, env={**os.environ, **env_of(other)})
        done = {}
        for part, p in procs.items():  # communicate: reads both pipes while it waits
            stdout, stderr = p.communicate(timeout=180)
            done[part] = subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)
    finally:
        for p in procs.values():  # `ip netns exec` execs the command: this is its pid
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:  # its own stop takes up to 4 x GRACE_S (plant, others, recorder, supervisor)
                    p.communicate(timeout=60)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.communicate()
    got = {part: _veth_rx_bytes(h['ns'], h['veth']) - before[part] for part, h in hosts.items()}
    return done['rig'], done['controllers'], out, got


def _payload_bytes(out, topics) -> int:
    """Return the CDR bytes the recording holds on ``topics`` (what had to cross the wire)."""
    from mcap.reader import make_reader

    with open(out, 'rb') as f:
        return sum(len(m.data) for _, ch, m in make_reader(f).iter_messages(topics=topics))


RIG_TOPICS = ['/clock', '/runway/excitation', '/airframe/state', '/airframe/accel',
              *(f'/gear/{g}/strut' for g in GEARS)]
VALVE_TOPICS = [f'/gear/{g}/valve_cmd' for g in GEARS]


def _assert_over_the_veth(out, got) -> None:
    # UDP across the veth (Fast DDS's shared memory is off, FASTDDS_BUILTIN_TRANSPORTS):
    # each side received at least the bytes of what the other side published.
    assert got['controllers'] >= _payload_bytes(out, RIG_TOPICS) > 0, got
    assert got['rig'] >= _payload_bytes(out, VALVE_TOPICS) > 0, got


def test_two_hosts_lockstep_equals_the_offline_simulator(two_hosts, tmp_path):
    offline = tmp_path / 'offline.mcap'
    sim = subprocess.Popen(  # meanwhile
        [sys.executable, '-m', 'gear_hil.cli.main', 'simulate', *TWO_HOSTS_ARGS, '--out',
         str(offline), '--json'], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        # Multicast discovery on the subnet, as docs/security.md says first.
        rig, ctl, out, got = _run_two_hosts(two_hosts, tmp_path, [], lambda other: {
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'})
        sim_out, sim_err = sim.communicate(timeout=120)
    finally:
        if sim.poll() is None:
            sim.kill()
            sim.communicate()
    assert rig.returncode == 0 and ctl.returncode == 0, rig.stderr + ctl.stderr
    side = json.loads(rig.stdout)
    assert side['part'] == 'rig' and side['plant_finished'] and side['steps'] == 500
    assert set(side['exit_codes']) == {'runway_node', 'plant_node'}
    doc = json.loads(ctl.stdout)
    assert set(doc['counts']) >= set(STEP_TOPICS)
    logs = {p.name for p in Path(doc['log_dir']).glob('*.log')}
    assert logs == {'recorder_node.log', 'supervisor.log', *(f'pid_{g}.log' for g in GEARS)}
    assert sim.returncode == 0, sim_err
    _assert_equals_offline(out, offline, ctl.stdout, sim_out)
    _assert_over_the_veth(out, got)
    assert json.loads(read_run(out).metadata['gear_hil']['config'])['part'] == 'controllers'


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_two_hosts_real_time_runs(two_hosts, tmp_path):
    # Static peers, on localhost discovery: the tightest setting of docs/security.md.
    rig, ctl, out, got = _run_two_hosts(
        two_hosts, tmp_path, ['--realtime', '--rate', '100'], lambda other: {
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'ROS_STATIC_PEERS': other,
            'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'})
    assert rig.returncode == 0 and ctl.returncode == 0, rig.stderr + ctl.stderr
    assert json.loads(rig.stdout)['plant_finished']
    counts = json.loads(ctl.stdout)['counts']
    for topic in STEP_TOPICS:  # 0.5 s at 100 Hz; the recorder ended once it held them all
        # (a controller that waited past its timeout also commands the safe position)
        assert counts[topic] == 50 or (topic in VALVE_TOPICS and counts[topic] > 50), topic
    assert read_run(out).metadata['gear_hil']['timing'] == 'realtime'
    _assert_over_the_veth(out, got)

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

"""Tests of ``gear-hil bench`` (gear_hil.cli.bench): option checks (the runs are benchmarks)."""

from gear_hil.cli import bench
import pytest


@pytest.mark.parametrize('argv, needle', [
    (['bench', '--batch', '0'], '--batch: must be >= 1'),
    (['bench', '--steps', '0'], '--steps: must be >= 1'),
])
def test_more_bad_input(cli, argv, needle):
    code, out, err = cli(*argv)
    assert code == 2 and err.count('\n') == 1 and needle in err


def test_run_bench_yields_a_markdown_table():
    lines = list(bench.run_bench(steps=2000, batch=2))
    assert lines[0].startswith('gear-hil bench: 2000 steps per run')
    assert lines[2] == '| run | mode | plant steps/s |'
    assert len(lines) == 4 + 4 and all(ln.startswith('| ') for ln in lines[2:])


def test_bench_flag_checks_its_file(one_line_error, tmp_path):
    one_line_error(['bench', '--analysis', tmp_path / 'none.mcap'], '--analysis')


def test_bench_lines_report_the_message_count(simulated):
    lines = list(bench.bench_lines(str(simulated[0]), repeats=1, library_messages=100))
    # 13 topics x 1500 steps: the 10 step topics and the controller state (v1.2)
    assert any('decode all 19,500 messages' in ln for ln in lines)
    assert lines[2] == '| measurement | each repeat | best |'
    assert 'first 100 messages' in lines[-1]


@pytest.mark.ros
def test_pingpong_measures_round_trips_between_two_processes():
    rate, p50_us, p99_us = bench.pingpong(100)  # its ping and pong started by stack.processes
    assert rate > 0.0 and 0.0 < p50_us <= p99_us


@pytest.mark.ros
def test_pingpong_on_raw_cdr_measures_round_trips_too():
    rate, p50_us, p99_us = bench.pingpong(100, 'raw')
    assert rate > 0.0 and 0.0 < p50_us <= p99_us


def test_child_cpu_reads_each_node_childs_cpu_time():
    import subprocess
    import sys

    # 0.5 s of CPU, then 1.5 s asleep: listed (once a second) and read before it ends.
    busy = ('import time\nt = time.process_time()\nwhile time.process_time() - t < 0.5: pass\n'
            'time.sleep(1.5)')
    with bench.ChildCpu(period_s=0.05) as cpu:
        # The last arguments only name the process as a pid_node's command line does.
        for _ in range(2):
            subprocess.run([sys.executable, '-c', busy, '-m', 'gear_control.node'], check=True)
    spent = cpu.by_node()
    assert set(spent) == {'pid_node'}
    assert 0.45 <= spent['pid_node'] <= 0.7


def test_child_cpu_measures_a_window_per_node_and_kind_of_thread():
    import subprocess
    import sys
    import time

    # Waits for a line, spends 0.5 s of CPU, says so, waits for another line and ends.
    busy = ('import sys, time\nsys.stdin.readline()\nt = time.process_time()\n'
            'while time.process_time() - t < 0.5: pass\nprint("done", flush=True)\n'
            'sys.stdin.readline()')
    with bench.ChildCpu(period_s=0.05, threads=True) as cpu:
        child = subprocess.Popen([sys.executable, '-c', busy, '-m', 'gear_sim.node'],
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        try:
            def read_after(t: float) -> None:  # a reading of the child after time t
                give_up = time.monotonic() + 60.0  # a dead sampler fails, never hangs
                while not any(ts > t and child.pid in r for ts, r in list(cpu.series)):
                    assert time.monotonic() < give_up, 'no reading of the child'
                    time.sleep(0.01)
            read_after(0.0)
            with open(f'/proc/{child.pid}/comm') as fh:
                kind = bench.thread_kind(fh.read().strip())  # 'python' or 'python3' ...
            t0 = time.time()
            read_after(t0)  # the window opens on a reading that holds the child
            child.stdin.write('go\n')
            child.stdin.flush()
            assert child.stdout.readline() == 'done\n'
            t1 = time.time()
            read_after(t1)
            t2 = time.time()
        finally:
            child.stdin.close()
            child.wait(10.0)
    ta, tb, spent = cpu.window(t0, t2)
    assert t0 <= ta < tb <= t2
    assert 0.45 <= spent['plant_node'] <= 0.7 and ('plant_node', kind) in spent
    assert sum(v for k, v in spent.items() if isinstance(k, tuple)) == pytest.approx(
        spent['plant_node'], abs=0.03)  # the threads add up to the process
    assert cpu.window(t2 + 1.0, t2 + 2.0) is None  # no reading inside


def test_a_thread_kind_drops_the_number():
    assert [bench.thread_kind(c) for c in ('dds.ev.17', 'dds.shm.7411', 'dds.shm.wd',
                                           'python')] == ['dds.ev', 'dds.shm', 'dds.shm.wd',
                                                          'python']


def test_the_steps_of_a_window_come_from_the_plants_progress_lines():
    log = ''.join(f'[INFO] [{t:.9f}] [plant_node]: progress {k}/4000\n'
                  for t, k in ((100.0, 1000), (101.0, 2000), (101.5, 3000), (102.5, 4000)))
    # 1000 steps/s, then 2000, then 1000: interpolated inside, refused outside.
    assert bench.steps_between(log, 100.5, 101.25) == pytest.approx(500.0 + 500.0)
    assert bench.steps_between(log, 100.0, 102.5) == pytest.approx(3000.0)
    assert bench.steps_between(log, 99.0, 101.0) is None
    assert bench.steps_between(log.splitlines()[0], 100.0, 100.0) is None


def test_the_plant_finish_line_is_read_in_both_timings():
    from gear_hil.nodes.telemetry import finish_message

    head = '[INFO] [1798189263.213644722] [plant_node]: '
    lock = bench.plant_finish('x\n' + head + finish_message(20000, 12.5, [5e-4, 7e-4]) + '\n')
    assert lock == {'end_s': pytest.approx(1798189263.213644722), 'steps_done': 20000,
                    'wall_s': 12.5, 'steps_per_s': 1600.0, 'rt_p50_us': 600.0,
                    'rt_p99_us': 698.0}
    real = bench.plant_finish(head + finish_message(30000, 60.002))
    assert real == {'end_s': pytest.approx(1798189263.213644722), 'steps_done': 30000,
                    'wall_s': 60.002}
    assert bench.plant_finish('[INFO] [1.0] [plant_node]: stepping') == {}


def test_the_fastdds_variants_add_the_runs_writer_times_one_by_one():
    from gear_hil.stack.fastdds import WRITER_TIMES

    variants = bench.fastdds_variants()
    assert list(variants) == ["Fast DDS's writer times", '+ nackSupressionDuration 10 ms']
    assert list(variants.values())[-1] == WRITER_TIMES  # the last is the run's profile


def test_the_fastdds_bench_gives_each_run_its_profile(monkeypatch):
    import os

    seen = []

    def fake_run(seconds, realtime, threads):
        with open(os.environ['FASTRTPS_DEFAULT_PROFILES_FILE']) as fh:
            xml = fh.read()
        seen.append(('nackSupression' in xml, '<leaseDuration>' in xml))
        n = len(seen)
        return {'ok': True, 'steps': 1000, 'steps_per_s': 1000.0 * n,  # 1000, 2000, ...
                'cpu_per_step_s': {'plant_node': 2e-4, 'pid_node': 1e-4, 'runway_node': 1e-4,
                                   'recorder_node': 1e-4, ('plant_node', 'dds.ev'): 2e-5,
                                   ('pid_node', 'dds.ev'): 1e-5, ('pid_node', 'python'): 5e-5}}
    monkeypatch.setenv('FASTRTPS_DEFAULT_PROFILES_FILE', '/etc/theirs.xml')  # put back after
    monkeypatch.setattr(bench, 'dds_run', fake_run)
    list(bench.fastdds_bench_lines(1, 1.0))
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == '/etc/theirs.xml'
    seen.clear()
    monkeypatch.delenv('FASTRTPS_DEFAULT_PROFILES_FILE')
    lines = list(bench.fastdds_bench_lines(2, 1.0))
    assert seen == [(False, True), (True, True)] * 2  # each with the run's lease
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in os.environ  # put back as it was
    assert lines[2] == "| round | Fast DDS's writer times | + nackSupressionDuration 10 ms |"
    # all six: 0.2 + 3 x 0.1 + 0.1 + 0.1 = 0.7 ms; event threads 20 + 3 x 10 = 50 us
    assert lines[4] == ('| 1 | 1,000 steps/s, 0.70 ms (dds.ev 50 us) | '
                        '2,000 steps/s, 0.70 ms (dds.ev 50 us) |')
    assert lines[-1] == '| mean | 2,000 steps/s, 0.70 ms | 3,000 steps/s, 0.70 ms |'


def test_the_fastdds_bench_refuses_a_users_profile(one_line_error, monkeypatch):
    monkeypatch.setenv('FASTRTPS_DEFAULT_PROFILES_FILE', '/etc/my.xml')
    one_line_error(['bench', '--fastdds'], 'FASTRTPS_DEFAULT_PROFILES_FILE')


@pytest.mark.parametrize('argv, needle', [
    (['bench', '--fastdds', '--pairs', '0'], '--pairs: must be >= 1'),
    (['bench', '--fastdds', '--controller', 'pid'], '--fastdds compares Fast DDS profiles'),
    (['bench', '--fastdds', '--imu'], '--imu and --fastdds are two benches'),
    (['bench', '--controller', 'skyhook', '--pairs', '0'], '--pairs: must be >= 1'),
    (['bench', '--controller', 'skyhook', '--realtime-seconds', '0'], '--realtime-seconds'),
    (['bench', '--controller', 'nope'], "unknown controller 'nope'"),
    (['bench', '--imu', '--pairs', '0'], '--pairs: must be >= 1'),
    (['bench', '--imu', '--lockstep-seconds', '0'], '--lockstep-seconds: must be > 0'),
    (['bench', '--imu', '--controller', 'pid'], '--imu compares compensated-skyhook'),
])
def test_bad_law_bench_input_is_one_line(one_line_error, argv, needle):
    one_line_error(argv, needle)


def test_a_law_bench_alternates_the_pid_and_the_law_in_one_table(monkeypatch):
    # The runs are gear-hil run's (tested there); here: the order and the table.
    calls = []

    def fake_run(seconds, realtime, rate_hz, law):
        calls.append((seconds, realtime, rate_hz, law))
        return {'ok': True, 'steps': 250, 'late_steps': 5.0 if law is None else 3.0,
                'late_fraction': 0.02 if law is None else 0.012}
    monkeypatch.setattr(bench, 'dds_run', fake_run)
    lines = list(bench.law_bench_lines(2, 0.5, 'LAW', 'compensated-skyhook'))
    assert [c[3] for c in calls] == [None, 'LAW', None, 'LAW']
    assert all(c[:3] == (0.5, True, 500.0) for c in calls)
    assert lines[2] == '| pair | pid | compensated-skyhook |'
    assert lines[4] == '| 1 | 5 of 250 (2.00 %) | 3 of 250 (1.20 %) |'
    assert lines[6] == '| mean | 2.00 % | 1.20 % |'


def test_the_imu_bench_alternates_the_law_without_and_with_the_imu(monkeypatch):
    calls = []

    def fake_run(seconds, realtime, law):
        imu = law.spec.needs_imu(law.params, 0.001)
        calls.append((seconds, realtime, law.name, imu))
        return {'ok': True, 'steps': 1000, 'steps_per_s': 800.0 if imu else 1000.0,
                'cpu_per_step_s': {'plant_node': 1e-3, 'pid_node': 5e-4, 'runway_node': 2.5e-4,
                                   'recorder_node': 2.5e-4 + 1e-3 * imu,
                                   ('plant_node', 'python'): 1.0}}  # kinds are not counted
    monkeypatch.setattr(bench, 'dds_run', fake_run)
    lines = list(bench.imu_bench_lines(2, 1.0))
    assert [c[3] for c in calls] == [False, True, False, True]
    assert all(c[:3] == (1.0, False, 'compensated-skyhook') for c in calls)
    assert lines[2] == '| pair | without the IMU | with the IMU |'
    # CPU per step: plant + 3 pid_node + runway + recorder, per step.
    assert lines[4] == '| 1 | 1,000 steps/s, 3.00 ms | 800 steps/s, 4.00 ms |'
    assert lines[6] == '| mean | 1,000 steps/s | 800 steps/s |'
    assert lines[-1] == 'The IMU costs 20.0 % of the lockstep rate here.'

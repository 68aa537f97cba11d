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

"""Tests of gear_hil.nodes.plant_loop: the plant's run without ROS (outbox, clock faked)."""

import math

from gear_hil.contract.node_params import PlantNodeParams
from gear_hil.contract.topics import ERROR, step_time_ns
from gear_hil.nodes.plant_loop import PlantLoop
from gear_sim import AirframePlant, OUTPUTS, PlantParams, ROW
import numpy as np
import pytest

DT = 0.001


class Done:
    """The node's done future, as far as the loop uses it."""

    def __init__(self):
        self.value = None

    def done(self):
        return self.value is not None

    def set_result(self, value):
        assert self.value is None, 'set twice'
        self.value = value


class Log:
    """A logger keeping (severity, line)."""

    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(('info', text))

    def warning(self, text):
        self.lines.append(('warning', text))

    def error(self, text):
        self.lines.append(('error', text))


class Out:
    """An outbox keeping every call, in order."""

    def __init__(self):
        self.calls = []

    def sample(self, k, struts):
        self.calls.append(('sample', k, struts))

    def airframe(self, k, signals):
        self.calls.append(('airframe', k, signals))

    def status(self, k, status):
        self.calls.append(('status', k, status))

    def fail(self):
        self.calls.append(('fail',))


def ticking():
    """Return a clock that is 1 ms later at each reading."""
    now = [0.0]

    def clock():
        now[0] += 1e-3
        return now[0]
    return clock


def _loop(now=None, **params):
    out, log, done = Out(), Log(), Done()
    clock = ticking() if now is None else (lambda: now[0])
    loop = PlantLoop(PlantNodeParams(**{'dt_s': DT, **params}), out, log, done, clock)
    return loop, out, log, done


def _feed(loop, k, commands=(1e-4, 2e-4, 3e-4)):
    t_ns = step_time_ns(k, DT)
    loop.add_runway(t_ns, (np.full(3, 1e-3 * k), np.zeros(3)))
    for i, c in enumerate(commands):
        loop.add_command(i, t_ns, c)


def test_lockstep_sends_the_next_sample_before_the_airframe_and_the_last_status_first():
    loop, out, log, done = _loop(duration_s=3 * DT)
    _feed(loop, 0)
    assert out.calls == [] and loop.core.step_index == 0  # not started: nothing taken
    loop.start()
    assert [c[:2] for c in out.calls] == [('sample', 0)]
    assert [i for i, *_ in out.calls[0][2]] == [0, 1, 2]  # every gear, no emulator
    assert log.lines == [('info', 'peers connected; running 3 steps, lockstep')]
    loop.advance()
    assert [c[:2] for c in out.calls[1:]] == [('sample', 1), ('airframe', 0)]
    for k in (1, 2):
        _feed(loop, k)
    assert [c[:2] for c in out.calls[3:]] == [('sample', 2), ('airframe', 1),
                                              ('status', 3), ('airframe', 2)]
    assert done.value is True and loop.core.step_index == 3
    assert out.calls[-2][2].values['step'] == 3 and len(loop.round_trip_s) == 3
    assert log.lines[-2] == ('info', 'progress 3/3')
    assert log.lines[-1][1].startswith('finished 3 steps in ')


def test_the_steps_are_the_offline_plants():
    loop, out, _, done = _loop(duration_s=4 * DT)
    loop.start()
    for k in range(4):
        _feed(loop, k)
    assert done.value is True
    ref, row = AirframePlant(PlantParams(), DT), np.zeros(ROW)
    airframe = [c for c in out.calls if c[0] == 'airframe']
    samples = [c for c in out.calls if c[0] == 'sample']
    for k in range(4):
        s, sd = ref.strut()
        assert [(v[1], v[2], v[3]) for v in samples[k][2]] == list(zip(s, sd, row[ROW - 3:]))
        ref.step(np.array([1e-4, 2e-4, 3e-4]), np.full(3, 1e-3 * k), np.zeros(3), record=row)
        assert airframe[k][1] == k
        assert airframe[k][2] == dict(zip(OUTPUTS, ref.outputs(row).values.tolist()))


def test_a_status_every_simulated_second():
    out, log = Out(), Log()
    loop = PlantLoop(PlantNodeParams(dt_s=0.1, duration_s=1.6), out, log, Done(), ticking())
    loop.start()
    for k in range(16):
        t_ns = step_time_ns(k, 0.1)
        loop.add_runway(t_ns, (np.zeros(3), np.zeros(3)))
        for i in range(3):
            loop.add_command(i, t_ns, 0.0)
    assert [c[1] for c in out.calls if c[0] == 'status'] == [10, 16]
    assert ('info', 'progress 10/16') in log.lines


@pytest.mark.parametrize('on_loss, fails', [('fail', True), ('passive', False)])
def test_watch_reports_a_silent_controller_once_it_waited_too_long(on_loss, fails):
    now = [0.0]
    loop, out, log, _ = _loop(now, duration_s=3 * DT, controller_timeout_s=0.3,
                              on_controller_loss=on_loss)
    loop.watch()
    assert out.calls == []  # not started
    loop.start()
    _feed(loop, 0, commands=(1e-4, 2e-4))  # right_main does not answer
    now[0] = 0.2
    loop.watch()
    assert [c[0] for c in out.calls] == ['sample']
    now[0] = 0.5
    loop.watch()
    status = [c for c in out.calls if c[0] == 'status'][0]
    assert status[1] == 0 and status[2].level == ERROR
    assert status[2].values == {'step': 0, 'lost': 'right_main'}
    assert [s for s, _ in log.lines].count('error') == 1
    assert (('fail',) in out.calls) is fails
    assert loop.core.step_index == (0 if fails else 1)  # passive: the step goes on


def test_a_malformed_message_is_counted_and_only_the_first_logged():
    loop, _, log, _ = _loop()

    def bad(msg):
        raise ValueError(f'bad {msg}')

    assert loop.read(bad, 1, 'dropped') is None and loop.read(bad, 2, 'dropped') is None
    assert loop.read(lambda m: m + 1, 1, 'dropped') == 2
    assert loop.inputs.malformed == 2
    assert log.lines == [('warning', 'malformed message (bad 1): dropped')]


def test_a_malformed_command_is_a_non_finite_one():
    loop, _, _, _ = _loop(duration_s=3 * DT)
    loop.start()
    _feed(loop, 0, commands=(1e-4, None, 3e-4))
    assert loop.core.step_index == 1
    assert loop.guard.counts['non_finite'].tolist() == [0, 1, 0]


def test_real_time_ticks_take_the_step_due_on_the_stepping_thread_and_time_it():
    now = [10.0]
    loop, out, _, done = _loop(now, duration_s=2 * DT, realtime=True)
    loop.start()
    thread = loop.stepping_thread(on_error=lambda exc: None)
    assert thread.name == 'plant-step' and not thread.is_alive() and loop.stepper is thread
    _feed(loop, 0)
    assert loop.core.step_index == 0  # real time: inputs never advance the loop
    for t in (10.001, 10.002):
        now[0] = t
        loop._tick()
    assert done.value is True and loop.core.step_index == 2
    assert loop.telemetry.summary()['steps'] == 2
    assert math.isclose(loop.telemetry.period_sum_s, 0.001)
    assert [c[:2] for c in out.calls if c[0] != 'status'] == [
        ('sample', 0), ('sample', 1), ('airframe', 0), ('airframe', 1)]
    (last,) = [c[2].values for c in out.calls if c[0] == 'status']  # diagnostic_updater's keys
    assert {k: last[k] for k in last if k[0].isupper()} == {
        'Events in window': '2', 'Events since startup': '2',
        'Duration of window (s)': '%f' % (10.002 - 10.0),
        'Actual frequency (Hz)': '%f' % (2 / (10.002 - 10.0)),
        'Target frequency (Hz)': '%f' % (1 / DT)}
    loop._tick()  # done: nothing more
    assert loop.core.step_index == 2

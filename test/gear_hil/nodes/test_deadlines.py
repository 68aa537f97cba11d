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

"""Absolute deadlines: no drift, late steps counted, catch-up keeps pace."""

from gear_hil.nodes.deadlines import Deadlines, SteppingThread
import pytest


def test_deadlines_are_absolute_and_do_not_drift():
    d = Deadlines(0.002, 10.0)
    assert d.wait_s(9.9995) == pytest.approx(0.0005)
    assert d.advance(10.0001) == 0
    # Step 1 ran 0.7 ms late; step 2 is still due at 10.004, not 10.0047.
    assert d.advance(10.0027) == 0
    assert d.due_s() == pytest.approx(10.004)
    assert d.wait_s(10.0030) == pytest.approx(0.001)


def test_falling_behind_is_counted_and_caught_up():
    d = Deadlines(0.001, 0.0)
    d.advance(0.0)
    # A 3.5 ms stall: step 1 starts 2.5 periods after its deadline.
    assert d.advance(0.0035) == 2
    assert d.overrun_steps == 1
    # The overdue steps are due at once (no wait) until the schedule is caught up.
    assert d.wait_s(0.0035) == 0.0 and d.advance(0.0035) == 1
    assert d.wait_s(0.0035) == 0.0 and d.advance(0.0035) == 0
    assert d.wait_s(0.0035) == pytest.approx(0.0005)
    assert d.overrun_steps == 2  # steps started a period or more late


@pytest.mark.parametrize('period, start', [(0.0, 0.0), (-1.0, 0.0), (float('nan'), 0.0),
                                           (0.001, float('inf'))])
def test_bad_arguments_raise_value_error(period, start):
    with pytest.raises(ValueError):
        Deadlines(period, start)


class FakeClock:
    """A clock that advances only when slept on, or by a step's own cost."""

    def __init__(self, cost_s=0.0):
        self.now, self.cost_s, self.slept = 100.0, cost_s, []

    def __call__(self):
        return self.now

    def sleep(self, s):
        self.slept.append(s)
        self.now += s


def test_stepping_thread_ticks_on_the_deadlines_until_finished():
    clock = FakeClock()
    ticks = []

    def tick():
        ticks.append(clock.now)
        clock.now += 0.0003 if len(ticks) != 3 else 0.0035  # step 3 stalls 3.5 ms

    t = SteppingThread(0.001, tick, lambda: len(ticks) >= 8, pytest.fail, clock=clock,
                       sleep=clock.sleep)
    t.run()  # in this thread: deterministic
    # Ticks at their deadlines 100.001 + k ms, except the stall's overdue ones, back to back.
    expect = [100.001, 100.002, 100.003, 100.0065, 100.0068, 100.0071, 100.0074, 100.008]
    assert ticks == pytest.approx(expect, abs=1e-9)
    # Periods behind: 2.5 (step 3), 1.8, 1.1, then 0.4: three steps a period or more late.
    assert t.deadlines.step == 8 and t.deadlines.overrun_steps == 3


def test_stepping_thread_hands_an_exception_to_its_owner_and_stops():
    errors = []

    def tick():
        raise FloatingPointError('boom')

    t = SteppingThread(0.001, tick, lambda: False, errors.append, name='x')
    t.start()
    t.join(5.0)
    assert not t.is_alive() and t.name == 'x'
    assert len(errors) == 1 and isinstance(errors[0], FloatingPointError)


def test_stop_ends_the_loop():
    t = SteppingThread(0.001, lambda: None, lambda: False, pytest.fail)
    t.start()
    t.stop()
    assert not t.is_alive()


def test_on_start_runs_first_in_the_stepping_thread():
    import threading

    seen = []
    t = SteppingThread(0.001, lambda: seen.append('tick'), lambda: len(seen) >= 3, pytest.fail,
                       on_start=lambda: seen.append(threading.current_thread().name),
                       name='plant-step')
    t.start()
    t.join(5.0)
    assert seen == ['plant-step', 'tick', 'tick']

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

"""The bridge's step and safety duties, on the fake driver (pure: no DDS, no clock)."""

import math

from gear_bridge.core import BridgeCore
from gear_bridge.driver import DriverError, make_driver
from gear_bridge.fake_driver import FakeDriver
from gear_bridge.params import BridgeParams
from gear_hil.base.errors import ParameterError
from gear_hil.contract.topics import ERROR, OK, step_time_ns
import pytest

DT = 0.002


class Outbox:
    def __init__(self):
        self.samples, self.statuses = [], []

    def sample(self, k, sample):
        self.samples.append((k, sample))

    def status(self, k, status):
        self.statuses.append((k, status.level, status.message, status.values))


def _core(**kw):
    cfg = BridgeParams(dt_s=DT, **kw)
    driver = FakeDriver(DT)
    driver.open()
    driver.enable()
    out = Outbox()
    return BridgeCore(cfg, driver, out), driver, out


def test_the_fake_rig_follows_the_valve_with_the_contract_sign():
    driver = FakeDriver(DT)
    with pytest.raises(DriverError, match='not open'):
        driver.read()
    driver.open()
    driver.write([0.0005, 0.0, 0.0])  # not enabled yet: neutral
    assert driver.read().force_n[0] == 0.0
    driver.enable()
    driver.write([0.0005, -0.0005, 0.0])
    force = driver.read().force_n
    assert force[0] == pytest.approx(-5000.0, rel=1e-3)
    assert force[1] == pytest.approx(5000.0, rel=1e-3)
    assert force[2] == 0.0  # Q = -K l|l|: +l gives negative effort
    driver.safe()
    driver.write([0.0005, 0.0005, 0.0005])
    assert driver.read().force_n == [0.0, 0.0, 0.0] and driver.enabled  # held safe, drive on
    driver.disable()
    assert not driver.enabled
    driver.write([0.0005, 0.0005, 0.0005])
    assert driver.read().force_n == [0.0, 0.0, 0.0]
    driver.enable()  # re-activated: the valves follow again
    driver.write([0.0005, 0.0, 0.0])
    assert driver.read().force_n[0] == pytest.approx(-5000.0, rel=1e-3)
    with pytest.raises(DriverError, match="unknown driver 'rig'"):
        make_driver('rig', DT)


def test_a_step_publishes_first_then_writes_the_newest_command_clipped():
    core, driver, out = _core()
    core.step()  # step 0: no command yet, the safe position
    assert out.samples[0][0] == 0 and out.samples[0][1].force_n == [0.0, 0.0, 0.0]
    core.command(0, step_time_ns(0, DT), 0.0005)   # the answers to sample 0
    core.command(1, step_time_ns(0, DT), 0.004)    # beyond the 1 mm spool travel
    core.command(2, step_time_ns(0, DT), None)     # malformed: non-finite
    written = core.step()
    assert list(written) == [0.0005, 0.001, 0.0]
    assert core.guard.counts['clipped'][1] == 1 and core.guard.counts['non_finite'][2] == 1
    core.step()
    assert out.samples[2][1].force_n[0] == pytest.approx(-5000.0, rel=1e-3)  # applied over step 1
    core.command(0, step_time_ns(0, DT), 0.0)  # older than the one held: ignored
    core.command(0, step_time_ns(900, DT), 0.0)  # stamped in the future: ignored
    assert core.guard.counts['future'][0] == 1
    assert core.step()[0] == 0.0005


def test_a_stale_command_goes_to_the_safe_position_and_says_so():
    core, driver, out = _core(command_timeout_s=0.01)  # 5 steps
    core.step()
    core.command(0, step_time_ns(0, DT), 0.0005)
    for _ in range(8):
        written = core.step()
    assert written[0] == 0.0
    stale = [s for s in out.statuses if 'nose: stale valve command' in s[2]]
    assert stale and stale[0][1] == ERROR and stale[0][0] == 6  # 6 steps after its stamp
    core.command(0, step_time_ns(core.k - 1, DT), 0.0005)
    assert core.step()[0] == 0.0005
    assert out.statuses[-1][2] == 'nose: valve commands applied again'
    assert out.statuses[-1][1] == OK


def test_the_periodic_status_and_the_estop():
    core, driver, out = _core(diagnostics_period_s=0.01)
    for i in range(3):
        core.command(0, step_time_ns(core.k, DT), math.nan)
        core.step()
    assert any(s[2].startswith('running; safe position') and s[1] == ERROR
               for s in out.statuses)

    class Pressed(FakeDriver):
        def read(self):
            sample = super().read()
            return type(sample)(**{**sample.__dict__, 'estop': True})
    core.driver = Pressed(DT)
    core.driver.open()
    core.step()
    assert out.statuses[-1][1] == ERROR and 'e-stop' in out.statuses[-1][2]


def test_parameters_are_checked_when_built():
    with pytest.raises(ParameterError, match='dt_s'):
        BridgeParams(dt_s=0.0)
    with pytest.raises(ParameterError, match="driver: unknown driver 'rig'; known: fake"):
        BridgeParams(driver='rig')
    assert BridgeParams().driver == ''  # no default: configure fails until one is named


def test_a_resumed_core_goes_on_from_the_clock_and_takes_the_new_commands():
    core, driver, out = _core()
    core.step()
    core.resume(500)  # re-activated 1 s later: step 500 is due
    core.resume(3)  # never back
    core.command(0, step_time_ns(500, DT), 0.0005)  # the answer to sample 500, before its step
    assert core.guard.counts['future'][0] == 0
    assert core.step()[0] == 0.0005 and out.samples[-1][0] == 500 and core.k == 501

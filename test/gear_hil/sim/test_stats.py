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

"""Tests of gear_hil.sim.stats: running moments equal the one-shot statistics."""

from gear_hil.sim.stats import RunningMoments
import numpy as np


def test_blocks_equal_one_pass():
    x = np.random.default_rng(0).normal(size=(1000, 4, 3))
    m = RunningMoments()
    for a, b in [(0, 10), (10, 10), (10, 600), (600, 1000)]:
        m.add(x[a:b])
    assert m.count == 1000
    np.testing.assert_allclose(m.mean, x.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(m.rms, np.sqrt((x ** 2).mean(axis=0)), rtol=1e-12)
    np.testing.assert_array_equal(m.peak, np.abs(x).max(axis=0))


def test_rms_of_a_known_signal():
    t = np.arange(100000) * 1e-3
    m = RunningMoments()
    m.add((2.0 * np.sin(2 * np.pi * 5.0 * t))[:, None])
    np.testing.assert_allclose(m.rms, [np.sqrt(2.0)], rtol=1e-9)

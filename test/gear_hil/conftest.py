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

"""What the tests of several gear_hil layers share (made here, not copied).

Recordings (an offline run, a recorder-like file, a killed one, a passive/active pair) and
checks: arrays equal to 1e-12, a PNG's size.
"""

import struct

from mcap.reader import make_reader
import numpy as np
import pytest

#: Steps of the ``recorder_like`` recording.
RECORDER_LIKE_STEPS = 3000


def _offline_mcap(path, mode, seed=0):
    """Write a 3 s offline run (dt 5 ms, settle 1 s) to ``path`` as the recorder would."""
    from gear_hil.base.params import from_mapping
    from gear_hil.nodes.export import write_offline_mcap
    from gear_hil.sim.simulate import SimConfig, simulate

    cfg = from_mapping(SimConfig, {'mode': mode, 'dt_s': 0.005, 'duration_s': 3.0,
                                   'settle_s': 1.0, 'runway': {'seed': seed}})
    write_offline_mcap(path, cfg, simulate(cfg, keep=True))
    return path


@pytest.fixture(scope='session')
def offline_mcap():
    """Return the writer of a short offline run (arguments: path, mode, seed)."""
    return _offline_mcap


def _recorder_like(path, finish=True):
    """Write a recording like the recorder's: metadata, then /clock and a strut per step."""
    from gear_hil.bag.writer import McapWriter
    from gear_hil.contract import messages as itf, topics
    from rclpy.serialization import serialize_message

    w = McapWriter(path, chunk_size=4096, metadata={'gear_hil': {'config': '{"dt_s": 0.001}'}})
    w.add_channel(topics.CLOCK, topics.TOPICS[topics.CLOCK],
                  metadata={'offered_qos_profiles': '- depth: 1000'})
    strut = topics.strut_topic('nose')
    w.add_channel(strut, topics.TOPICS[strut])
    for k in range(RECORDER_LIKE_STEPS):
        t = k * 1_000_000
        w.write(topics.CLOCK, serialize_message(itf.clock_msg(t)), t)
        w.write(strut, serialize_message(itf.strut_msg('nose', t, 0.01 * k, 0.0, 1.0)), t)
    if finish:
        w.finish()
    return w


@pytest.fixture(scope='session')
def recorder_like():
    """Return the writer of a recorder-like file (arguments: path, finish)."""
    return _recorder_like


@pytest.fixture
def killed(tmp_path):
    """Return the file a SIGKILLed recorder leaves: no summary, no footer, a torn chunk."""
    whole = tmp_path / 'whole.mcap'
    _recorder_like(whole)
    data = whole.read_bytes()
    with open(whole, 'rb') as f:
        assert make_reader(f).get_summary() is not None  # the whole file is finished
    cut = tmp_path / 'killed.mcap'
    # Cut in the middle of the data section: the last chunk is torn, the summary gone.
    cut.write_bytes(data[:int(len(data) * 0.6)])
    return cut


@pytest.fixture(scope='module')
def runs(tmp_path_factory, offline_mcap):
    """Return a passive and an active recording of the same runway, made once per module.

    ``{'dir': their folder, 'passive': path, 'active': path}``. A module whose tests need
    more (``gear-hil report`` run on them) overrides ``runs``, asking for this one.
    """
    d = tmp_path_factory.mktemp('pair')
    return {'dir': d, 'passive': offline_mcap(d / 'passive.mcap', 'passive'),
            'active': offline_mcap(d / 'active.mcap', 'active')}


@pytest.fixture(scope='session')
def assert_close():
    """Return a check: ACTUAL equals EXPECTED (as float arrays) to ``atol`` (1e-12), rtol 0."""
    def check(actual, expected, atol=1e-12):
        np.testing.assert_allclose(np.asarray(actual, float), np.asarray(expected, float),
                                   rtol=0, atol=atol)
    return check


@pytest.fixture(scope='session')
def png_size():
    """Return a reader of a PNG file: ``((width, height), size in bytes)``.

    It asserts that the file is a PNG (its signature, then the IHDR chunk).
    """
    def read(path):
        data = path.read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and data[12:16] == b'IHDR'
        return struct.unpack('>II', data[16:24]), len(data)
    return read

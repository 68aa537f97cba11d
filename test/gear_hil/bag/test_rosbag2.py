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

"""Tests of gear_hil.bag.rosbag2: bag folders and rosbag2's metadata, as Jazzy writes them."""

from gear_hil.bag.reader import read_run
from gear_hil.bag.rosbag2 import (BAG_VERSION, is_bag_folder, recording_file, recording_files,
                                  ROS_DISTRO)
from gear_hil.bag.writer import new_recording
from gear_hil.base.errors import RecordingExistsError, RecordingFormatError
from mcap.reader import make_reader
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
import yaml


def test_the_output_rule_is_ros2_bag_records():
    assert not is_bag_folder('run.mcap') and not is_bag_folder('a/RUN.MCAP')
    assert is_bag_folder('run1') and is_bag_folder('run1/') and is_bag_folder('bags/run.v2')


def _rosbag2_records(path):
    with open(path, 'rb') as f:
        return [m.metadata for m in make_reader(f).iter_metadata() if m.name == 'rosbag2']


def test_every_mcap_carries_rosbag2s_metadata_record(tmp_path, four):
    path = tmp_path / 'run.mcap'
    four.write(path)
    first, last = _rosbag2_records(path)  # at open and at close, as Jazzy's plugin writes it
    assert first['ROS_DISTRO'] == last['ROS_DISTRO'] == ROS_DISTRO == 'jazzy'
    start = yaml.safe_load(first['serialized_metadata'])
    assert start['message_count'] == 0 and start['topics_with_message_count'] == []
    meta = yaml.safe_load(last['serialized_metadata'])
    assert (meta['version'], meta['storage_identifier'], meta['ros_distro']) == (
        BAG_VERSION, 'mcap', 'jazzy')
    assert meta['message_count'] == 160 and meta['relative_file_paths'] == ['run.mcap']
    assert meta['starting_time'] == {'nanoseconds_since_epoch': 5_000_000_000}  # log times
    assert meta['duration'] == {'nanoseconds': 39_000_000}
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert set(topics) == set(four.types) and all(t['message_count'] == 40
                                                  for t in topics.values())
    (qos,) = topics['/accel']['topic_metadata']['offered_qos_profiles']  # v9: a list, by name
    assert (qos['depth'], qos['reliability'], qos['durability']) == (
        7, 'best_effort', 'transient_local')


def test_a_bag_folder_opens_in_rosbags_reader_unmodified(tmp_path, four):
    bag = tmp_path / 'run1'
    runs = four.write(bag, bag_folder=True, custom_data={'timing': 'lockstep'})
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'run1_0.mcap']
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info == yaml.safe_load(_rosbag2_records(bag / 'run1_0.mcap')[-1]
                                  ['serialized_metadata'])
    assert info['files'][0]['path'] == 'run1_0.mcap' and info['files'][0]['message_count'] == 160
    store = get_typestore(Stores.ROS2_JAZZY)
    seen = {t: 0 for t in four.types}
    with Reader(bag) as reader:
        assert reader.message_count == 160 and reader.ros_distro == 'jazzy'
        assert reader.storage.metadata.custom == {'timing': 'lockstep'}
        assert {c.topic: c.msgtype for c in reader.connections} == four.types
        for conn, log_time, raw in reader.messages():
            ns, _, orig, _ = runs[conn.topic][seen[conn.topic]]
            assert log_time == ns
            four.assert_same(orig, store.deserialize_cdr(raw, conn.msgtype))
            seen[conn.topic] += 1
    assert seen == {t: 40 for t in four.types}
    assert read_run(bag).counts == read_run(bag / 'run1_0.mcap').counts  # either path reads
    assert recording_file(bag) == bag / 'run1_0.mcap'


def test_a_bag_folder_is_never_overwritten(tmp_path):
    (tmp_path / 'taken').mkdir()
    with pytest.raises(RecordingExistsError):
        new_recording(tmp_path / 'taken')
    assert list((tmp_path / 'taken').iterdir()) == []


def test_recording_files_of_files_and_folders(tmp_path, four):
    four.write(tmp_path / 'a.mcap')
    assert recording_files(tmp_path / 'a.mcap') == [tmp_path / 'a.mcap']
    bag = tmp_path / 'killed'  # a killed writer's folder: its file, no metadata.yaml
    bag.mkdir()
    (bag / 'killed_0.mcap').write_bytes((tmp_path / 'a.mcap').read_bytes())
    assert recording_file(bag) == bag / 'killed_0.mcap'
    (bag / 'other.mcap').write_bytes(b'')
    with pytest.raises(RecordingFormatError, match='several .mcap files'):
        recording_files(bag)
    (bag / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'storage_identifier': 'mcap', 'relative_file_paths': ['killed_0.mcap', 'other.mcap']}}))
    with pytest.raises(RecordingFormatError, match='a bag of 2 files'):
        recording_file(bag)


def test_a_killed_recorders_bag_folder_is_recovered(tmp_path, four):
    from gear_hil.bag.recover import recover

    bag = tmp_path / 'killed'
    four.write(bag, bag_folder=True, chunk_size=2048)
    (bag / 'metadata.yaml').unlink()  # as a killed writer leaves it: no metadata.yaml, ...
    file = bag / 'killed_0.mcap'
    file.write_bytes(file.read_bytes()[:file.stat().st_size // 2])  # ... its file cut short
    res = recover(bag, tmp_path / 'whole.mcap')
    assert not res.source_finished and 0 < res.messages < 160
    assert sum(read_run(tmp_path / 'whole.mcap').counts.values()) == res.messages
    meta = yaml.safe_load(_rosbag2_records(tmp_path / 'whole.mcap')[-1]['serialized_metadata'])
    assert meta['message_count'] == res.messages  # rosbag2's record says what it holds
    assert len(_rosbag2_records(tmp_path / 'whole.mcap')) == 1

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

"""rosbag2's bag folder and metadata, as Jazzy's rosbag2 writes them (pure: no rclpy).

A recording is either one MCAP file or a rosbag2 bag folder (:func:`is_bag_folder`): a path
that does not end in ``.mcap`` names a folder, as ``ros2 bag record -o NAME`` does. The
folder is created new (never an existing one) and holds ``NAME_0.mcap`` and, once the
writer finishes, ``metadata.yaml``: ``rosbag2_bagfile_information`` in rosbag2_storage's
BagMetadata layout, version 9 (Jazzy's; offered QoS profiles as a YAML list, policies by
name). Every MCAP file gear_hil writes, folder or not, also carries that metadata as
rosbag2's MCAP storage plugin does: a metadata record named ``rosbag2`` with
``serialized_metadata`` (the same BagMetadata) and ``ROS_DISTRO`` (``jazzy``; the key
Humble's plugin wrote, which Jazzy's still reads).

:func:`recording_files` turns a recording path (file or folder) into its MCAP files; a
folder without metadata.yaml (its writer was killed) is read from its one MCAP file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable, Mapping, NamedTuple

from gear_hil.base.errors import RecordingFormatError
import yaml

__all__ = ['BAG_VERSION', 'METADATA_FILE', 'ROS_DISTRO', 'ROSBAG2_RECORD', 'BagTopic',
           'bag_file_name', 'bag_metadata', 'is_bag_folder', 'metadata_yaml',
           'recording_file', 'recording_files', 'serialized_metadata']

#: The ROS 2 distribution gear_hil's recordings are written for (rclpy wheels of Jazzy).
ROS_DISTRO = 'jazzy'
#: rosbag2_storage's BagMetadata version in Jazzy.
BAG_VERSION = 9
#: The name of the MCAP metadata record of rosbag2's MCAP storage plugin.
ROSBAG2_RECORD = 'rosbag2'
METADATA_FILE = 'metadata.yaml'
STORAGE_IDENTIFIER = 'mcap'


class BagTopic(NamedTuple):
    """One topic of a bag: name, type, serialization format, QoS profiles, hash, count."""

    name: str
    type_name: str
    serialization_format: str
    offered_qos_profiles: list
    type_description_hash: str
    message_count: int


def is_bag_folder(path: str | os.PathLike[str]) -> bool:
    """Return whether an output path names a bag folder (it does not end in ``.mcap``)."""
    return Path(path).suffix.lower() != '.mcap'


def bag_file_name(folder: str | os.PathLike[str]) -> str:
    """Return the MCAP file of a bag folder, as ``ros2 bag record``: ``<folder name>_0.mcap``."""
    return f'{Path(folder).name}_0.mcap'


def bag_metadata(file_name: str, topics: Iterable[BagTopic], start_ns: int, end_ns: int,
                 custom_data: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Return rosbag2's BagMetadata (version 9) of one MCAP file, as a plain mapping.

    ``start_ns`` and ``end_ns`` are the first and last log times (0 and 0 for no message).
    Compression fields are empty: MCAP chunk compression is not rosbag2_compression's.
    """
    topics = list(topics)
    count = sum(t.message_count for t in topics)
    duration = {'nanoseconds': int(end_ns - start_ns)}
    start = {'nanoseconds_since_epoch': int(start_ns)}
    return {
        'version': BAG_VERSION,
        'storage_identifier': STORAGE_IDENTIFIER,
        'duration': duration,
        'starting_time': start,
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.type_name,
                                'serialization_format': t.serialization_format,
                                'offered_qos_profiles': list(t.offered_qos_profiles),
                                'type_description_hash': t.type_description_hash},
             'message_count': t.message_count} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': dict(start), 'duration': dict(duration),
                   'message_count': count}],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ROS_DISTRO,
    }


def _dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)


def serialized_metadata(metadata: Mapping[str, Any]) -> dict[str, str]:
    """Return the ``rosbag2`` MCAP metadata record of a BagMetadata mapping."""
    return {'serialized_metadata': _dump(dict(metadata)), 'ROS_DISTRO': ROS_DISTRO}


def metadata_yaml(metadata: Mapping[str, Any]) -> str:
    """Return the text of a bag folder's metadata.yaml."""
    return _dump({'rosbag2_bagfile_information': dict(metadata)})


def _listed_files(path: Path, meta: Path) -> list[Path]:
    try:
        info = yaml.safe_load(meta.read_text(encoding='utf-8'))['rosbag2_bagfile_information']
        storage = info.get('storage_identifier', '')
        files = [str(f) for f in info['relative_file_paths']]
    except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError,
            AttributeError) as err:
        raise RecordingFormatError(f'{meta}: not a rosbag2 metadata file ({err})') from None
    if storage != STORAGE_IDENTIFIER:
        raise RecordingFormatError(
            f'{path}: rosbag2 storage {storage!r} is not supported, only mcap (convert with '
            '`ros2 bag convert`)')
    if not files:
        raise RecordingFormatError(f'{meta}: lists no files')
    out = []
    for name in files:
        file = path / Path(name).name
        if not file.is_file():
            raise RecordingFormatError(f'{path}: {name}, listed in metadata.yaml, is missing')
        if file.suffix != '.mcap':
            raise RecordingFormatError(f'{path}: {name} is not an .mcap file (compressed '
                                       'bag files are not supported)')
        out.append(file)
    return out


def recording_files(path: str | os.PathLike[str]) -> list[Path]:
    """Return the MCAP files of a recording: the file itself, or a bag folder's files.

    A bag folder lists its files in metadata.yaml; one without it (its writer was killed
    before writing it) is read from its one ``.mcap`` file.

    Raises
    ------
    RecordingFormatError
        A folder that is not a readable mcap bag.

    """
    path = Path(path)
    if not path.is_dir():
        return [path]
    meta = path / METADATA_FILE
    if meta.is_file():
        return _listed_files(path, meta)
    found = sorted(path.glob('*.mcap'))
    if len(found) == 1:
        return found
    raise RecordingFormatError(
        f'{path}: a directory without metadata.yaml and '
        f'{"no" if not found else "several"} .mcap files is not a rosbag2 recording')


def recording_file(path: str | os.PathLike[str]) -> Path:
    """Return the one MCAP file of a recording (a file, or a bag folder of one file).

    Raises
    ------
    RecordingFormatError
        Not a readable bag folder, or a folder of several files.

    """
    files = recording_files(path)
    if len(files) > 1:
        raise RecordingFormatError(
            f'{path}: a bag of {len(files)} files; this reads one (name one of its .mcap files)')
    return files[0]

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

"""``gear-hil recover BROKEN.mcap OUT.mcap``: a complete MCAP from a recording cut short.

A recorder that is SIGKILLed (or a machine that loses power) leaves an MCAP file without its
summary and footer: every chunk it completed is on disk (the recorder closes a chunk at
least every 0.5 s), the open chunk is lost. :func:`recover` reads every intact record of such
a file with the ``mcap`` library (CRCs checked, the torn tail ignored, as
:mod:`gear_hil.bag.reader` does: :func:`gear_hil.bag.mcapfile.records`) and writes a new,
finished file with the same header profile, schemas, channels (topic, encoding, metadata),
metadata records and messages (log and publish times, sequence numbers), plus one metadata
record ``gear_hil.recovered`` saying where it came from. If the source has no
``gear_hil.counts`` record (the recorder writes it on a clean stop only), one is added with
the counts recovered. rosbag2's ``rosbag2`` record is written anew, with what was recovered
(:mod:`gear_hil.bag.rosbag2`). ``BROKEN`` may be a bag folder (a killed recorder's, without
metadata.yaml). The output is never an existing file; on any error no output is left
behind.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path

from gear_hil.base.errors import RecordingFormatError

COUNTS = 'gear_hil.counts'
RECOVERED = 'gear_hil.recovered'
#: Messages between two progress reports.
PROGRESS_EVERY = 5000


@dataclass(frozen=True)
class Recovered:
    """What :func:`recover` wrote."""

    out_path: Path
    messages: int
    counts: dict
    source_finished: bool
    last_log_time_ns: int


def recover(broken: str | os.PathLike[str], out: str | os.PathLike[str],
            progress=None) -> Recovered:
    """Copy every intact record of ``broken`` into the new finished MCAP ``out``.

    Parameters
    ----------
    broken : str or Path
        An MCAP file, finished or not, or a bag folder of one (a killed recorder's folder
        has no metadata.yaml).
    out : str or Path
        The file to create; it must not exist and its directory must.
    progress : callable, optional
        Called as ``progress(bytes_read, bytes_total)`` of ``broken`` now and then, and
        with ``bytes_read == bytes_total`` once every record was read.

    Returns
    -------
    Recovered

    Raises
    ------
    RecordingError
        ``broken`` is missing, not MCAP or corrupt before its torn tail; ``out`` exists.

    """
    from gear_hil.bag.mcapfile import has_footer, records
    from gear_hil.bag.rosbag2 import (bag_metadata, BagTopic, recording_file, ROSBAG2_RECORD,
                                      serialized_metadata)
    import yaml
    from gear_hil.bag.writer import DEFAULT_CHUNK_SIZE, LIBRARY
    from gear_hil.base.errors import RecordingExistsError
    from mcap.records import Channel, Header, Message, Metadata, Schema
    from mcap.writer import CompressionType, Writer

    broken, out = Path(broken), Path(out)
    if broken.is_dir():
        broken = recording_file(broken)
    if not broken.is_file():
        raise RecordingFormatError(f'{broken}: no such file')
    if out.exists() or out.is_symlink():
        raise RecordingExistsError(str(out))
    if not out.parent.is_dir():
        raise RecordingFormatError(f'{out}: directory {out.parent} does not exist')
    total = broken.stat().st_size
    with open(broken, 'rb') as f:
        finished = has_footer(f, total)
    try:
        fh = open(out, 'xb')
    except FileExistsError:
        raise RecordingExistsError(str(out)) from None
    counts: dict[str, int] = {}
    n = last = 0
    try:
        with fh:
            writer = Writer(fh, chunk_size=DEFAULT_CHUNK_SIZE, compression=CompressionType.ZSTD,
                            enable_data_crcs=True)
            schemas: dict[int, int] = {}
            channels: dict[int, tuple[int, str]] = {}  # source id -> (new id, topic)
            names: set[str] = {ROSBAG2_RECORD}  # rosbag2's record: written anew, at the end
            types: dict[int, str] = {}
            topics: dict[str, tuple] = {}  # topic: type, encoding, QoS YAML, hash
            first = None
            started = False
            source = []
            for record in records(broken, source.append):
                if isinstance(record, Header):
                    writer.start(profile=record.profile, library=LIBRARY)
                    started = True
                elif not started:
                    raise RecordingFormatError(f'{broken}: corrupt MCAP file (no header)')
                elif isinstance(record, Schema) and record.id not in schemas:
                    schemas[record.id] = writer.register_schema(
                        name=record.name, encoding=record.encoding, data=record.data)
                    types[record.id] = record.name
                elif isinstance(record, Channel) and record.id not in channels:
                    if record.schema_id and record.schema_id not in schemas:
                        raise RecordingFormatError(
                            f'{broken}: corrupt MCAP file (channel {record.topic} has no schema)')
                    new_id = writer.register_channel(
                        topic=record.topic, message_encoding=record.message_encoding,
                        schema_id=schemas.get(record.schema_id, 0),
                        metadata=dict(record.metadata))
                    channels[record.id] = (new_id, record.topic)
                    counts.setdefault(record.topic, 0)
                    topics.setdefault(record.topic, (
                        types.get(record.schema_id, ''), record.message_encoding,
                        record.metadata.get('offered_qos_profiles', '[]'),
                        record.metadata.get('topic_type_hash', '')))
                elif isinstance(record, Metadata) and record.name not in names:
                    writer.add_metadata(record.name, dict(record.metadata))
                    names.add(record.name)
                elif isinstance(record, Message):
                    if record.channel_id not in channels:
                        raise RecordingFormatError(f'{broken}: corrupt MCAP file (message on '
                                                   f'unknown channel {record.channel_id})')
                    channel_id, topic = channels[record.channel_id]
                    writer.add_message(channel_id=channel_id,
                                       log_time=record.log_time, data=record.data,
                                       publish_time=record.publish_time,
                                       sequence=record.sequence)
                    counts[topic] += 1
                    n += 1
                    last = max(last, record.log_time)
                    first = record.log_time if first is None else min(first, record.log_time)
                    if progress is not None and n % PROGRESS_EVERY == 0:
                        progress(source[0].tell(), total)
            if not started:
                raise RecordingFormatError(f'{broken}: corrupt MCAP file (no header)')
            if progress is not None:
                progress(total, total)  # the torn tail of an unfinished file is never read
            if COUNTS not in names:
                writer.add_metadata(COUNTS, {'expected_steps': '0',
                                             **{t: str(c) for t, c in counts.items()}})
            writer.add_metadata(ROSBAG2_RECORD, serialized_metadata(bag_metadata(
                out.name, [BagTopic(t, ty, enc, yaml.safe_load(q) or [], h, counts[t])
                           for t, (ty, enc, q, h) in topics.items()],
                first or 0, last if first is not None else 0)))
            writer.add_metadata(RECOVERED, {'source': str(broken),
                                            'source_finished': str(finished).lower(),
                                            'messages': str(n),
                                            'last_log_time_ns': str(last)})
            writer.finish()
    except BaseException:
        out.unlink(missing_ok=True)
        raise
    return Recovered(out, n, counts, finished, last)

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

"""The DDS environment of the run's children: own domain, localhost discovery, Fast DDS profile.

:func:`isolated_env` is the environment every child of ``gear-hil run`` and ``gear-hil
conformance`` starts with; :func:`fastdds_env` adds the run's Fast DDS profile (a short
participant lease, and for a restarted process a participant id of its own). docs/faults.md,
"Rejoining after a restart", has the measurements behind both.
"""

from __future__ import annotations

import os
from pathlib import Path
import random

#: Participant ids of restarted processes: above those Fast DDS hands out to the run's
#: first processes (0, 1, ... in start order; at most 9) and inside the range of ids
#: that localhost discovery probes (measured: ids 20 and 21, 30 and 31 find each other;
#: 40 and 41, 101 and 102 never do). After 12 restarts the ids are used again.
RESTART_PARTICIPANT_IDS = range(20, 32)
#: Participant lease (what each process announces): a process that dies without saying so
#: is dropped by the others after this long, not after Fast DDS's 20 s, so that it no longer
#: holds their writers' history for a reader that will never acknowledge it.
LEASE_S = 2.0
LEASE_ANNOUNCEMENT_S = 0.5
#: Every reliable writer ignores a NACK this soon after it sent the sample (Fast DDS's
#: ``nackSupressionDuration``, default 0). At 0, each write wakes the writer's event
#: thread at once to end the suppression: in lockstep, four fifths of the event threads' CPU
#: and a tenth or more of all the stack's (docs/performance.md, "The Fast DDS writer
#: profile", measured). The cost: a sample that a reader lost and asked for within this
#: time is resent only after the writer's next heartbeat (Fast DDS's period, 3 s).
NACK_SUPPRESSION_S = 0.010
#: The run's writer times: Fast DDS's XML tag (its own spelling) and the value, s. Measured
#: and not kept: ``heartbeatPeriod`` 0.1 s, for quicker repairs that no run has needed
#: (docs/performance.md).
WRITER_TIMES = (('nackSupressionDuration', NACK_SUPPRESSION_S),)
_PROFILE_XML = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="gear_hil_run" is_default_profile="true">
    <rtps>{participant_id}
      <builtin>
        <discovery_config>
          <leaseDuration>{lease}</leaseDuration>
          <leaseAnnouncement>{announcement}</leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>{writer}
</profiles>
"""
_WRITER_XML = """
  <data_writer profile_name="gear_hil_writer" is_default_profile="true">
    <times>{times}
    </times>
  </data_writer>"""


def isolated_env(domain_id: int | None) -> dict[str, str]:
    """Return the environment of the children: own domain, localhost discovery, unbuffered.

    The nodes' numpy work is a few values per step, so OpenBLAS gets one thread (unless the
    caller chose otherwise): no idle worker threads per process, none under SCHED_FIFO.
    """
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 101) if domain_id is None
                               else domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('OPENBLAS_NUM_THREADS', '1')
    return env


def network_env(domain_id: int) -> dict[str, str]:
    """Return the environment of the children of one side of a run across machines.

    As :func:`isolated_env`, but discovery is the user's: ``ROS_AUTOMATIC_DISCOVERY_RANGE``
    and ``ROS_STATIC_PEERS`` are kept as the shell set them (docs/security.md, "Running
    across machines"), and the domain is the one both sides were given.
    """
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('OPENBLAS_NUM_THREADS', '1')
    return env


def discovery_problem(env: dict[str, str]) -> str | None:
    """Return why nodes started with ``env`` cannot find another machine, or None.

    They can with ``ROS_AUTOMATIC_DISCOVERY_RANGE`` ``SUBNET`` (or ``SYSTEM_DEFAULT``), or
    with ``ROS_STATIC_PEERS`` set and a range other than ``OFF``; unset, gear_hil's nodes
    stay on ``LOCALHOST``.
    """
    scope = env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '').strip().upper()
    peers = env.get('ROS_STATIC_PEERS', '').strip()
    if scope in ('SUBNET', 'SYSTEM_DEFAULT') or (peers and scope != 'OFF'):
        return None
    shown = scope or 'unset (LOCALHOST)'
    return (f'ROS_AUTOMATIC_DISCOVERY_RANGE is {shown} and ROS_STATIC_PEERS '
            f'{"is empty" if not peers else "does not count with OFF"}: the other machine '
            'is never found; set ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, or ROS_STATIC_PEERS '
            "to the other machine's address (docs/security.md)")


def restart_participant_id(restarts: int) -> int:
    """Return the participant id of a run's ``restarts``-th restart (1, 2, ...).

    Each restart takes the next of :data:`RESTART_PARTICIPANT_IDS`, from the first again
    after the last.
    """
    return RESTART_PARTICIPANT_IDS[(restarts - 1) % len(RESTART_PARTICIPANT_IDS)]


def _duration(t_s: float) -> str:
    ns = int(round(t_s * 1e9))
    return f'<sec>{ns // 1_000_000_000}</sec><nanosec>{ns % 1_000_000_000}</nanosec>'


def profile_xml(participant_id: int | None = None,
                writer_times: tuple[tuple[str, float], ...] = WRITER_TIMES) -> str:
    """Return the run's Fast DDS profile: the lease, ``writer_times``, and an id if given.

    ``writer_times`` are (Fast DDS tag, seconds) pairs of the default data writer's
    ``<times>``; none leaves Fast DDS's defaults (``gear-hil bench --fastdds`` compares).
    """
    pid = ('' if participant_id is None else
           f'\n      <participantID>{participant_id}</participantID>')
    times = ''.join(f'\n      <{tag}>{_duration(t)}</{tag}>' for tag, t in writer_times)
    return _PROFILE_XML.format(participant_id=pid, lease=_duration(LEASE_S),
                               announcement=_duration(LEASE_ANNOUNCEMENT_S),
                               writer=_WRITER_XML.format(times=times) if times else '')


def fastdds_env(env: dict[str, str], log_dir: Path,
                participant_id: int | None = None) -> dict[str, str]:
    """Return a child's environment with the run's Fast DDS profile (lease, writers, an id).

    Every process announces a short lease (:data:`LEASE_S`), and its reliable writers suppress
    early NACKs (:data:`NACK_SUPPRESSION_S`). A restarted process also gets
    a participant id of its own: Fast DDS gives a new participant the lowest free id, which
    after a SIGKILL is the dead process's, and the others match a newcomer at the dead one's
    locators only seconds later (docs/faults.md, "Rejoining after a restart", measured). A
    profiles file the user set is kept as it is (and with it Fast DDS's 20 s lease and
    writer times).
    """
    if env.get('FASTRTPS_DEFAULT_PROFILES_FILE'):  # the variable Fast DDS 2.x reads
        return env
    name = 'fastdds.xml' if participant_id is None else f'fastdds-{participant_id}.xml'
    path = log_dir / name
    if not path.exists():
        path.write_text(profile_xml(participant_id))
    return {**env, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(path)}

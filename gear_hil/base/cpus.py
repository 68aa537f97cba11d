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

"""Where the run's processes run: CPU lists and the run's CPU layout (pure: no rclpy).

A CPU list is written as Linux writes it (``taskset -c``, ``isolcpus=``, cpusets):
``"0"``, ``"0,2"``, ``"0-3,6"``; the empty string means no pinning.

:func:`layout` is ``gear-hil run --cpu-layout``. ``"none"`` (the default) leaves placement
to the kernel. ``"split"`` puts the control loop (the plant and the three pid_nodes, which
answer each other every step) on the first CPU and the other processes (runway, recorder,
fault relay) on the rest, so that no wake-up in the loop crosses CPUs. On the 2-vCPU
development VM split measured no faster in lockstep and far worse in real time (the
loop's SCHED_FIFO threads then queue on one CPU): docs/performance.md.
"""

from __future__ import annotations

import array
from typing import Any, Iterable

#: The processes that answer each other every step (they share the loop's CPU).
LOOP_NODES = ('plant_node', 'pid_nose', 'pid_left_main', 'pid_right_main', 'central_controller')
#: Layouts of ``gear-hil run --cpu-layout``.
LAYOUTS = ('none', 'split')
#: Highest CPU number accepted in a list (Linux's own limit is lower on most machines).
MAX_CPU = 4095


def parse_cpu_list(text: str) -> frozenset[int]:
    """Return the CPUs of a Linux CPU list (``"0-2,5"``); ``""`` gives the empty set.

    Raises
    ------
    ValueError
        Not a CPU list: names the part that is not a CPU number or an ``a-b`` range.
    """
    if not isinstance(text, str):
        raise ValueError(f'expected a CPU list such as "0" or "0-1,3", got {text!r}')
    cpus: set[int] = set()
    if not text.strip():
        return frozenset()
    for part in (p.strip() for p in text.split(',')):
        lo, dash, hi = part.partition('-')
        if not (lo.isascii() and lo.isdigit()) or (dash and not (hi.isascii() and hi.isdigit())):
            raise ValueError(f'{part!r} is not a CPU number or range (a CPU list is written '
                             'like "0" or "0-1,3")')
        first = int(lo)
        last = int(hi) if dash else first
        if first > last:
            raise ValueError(f'range {part!r} goes down')
        if last > MAX_CPU:
            raise ValueError(f'CPU {last} is above {MAX_CPU}')
        cpus.update(range(first, last + 1))
    return frozenset(cpus)


def cpu_list_text(value: Any) -> Any:
    """Return a CPU given as an integer, or CPUs as a sequence of integers, as CPU-list text.

    So that ``cpu_affinity: 1`` and ``cpu_affinity: [0, 1]`` (YAML, ``-p``; rclpy gives an
    integer array as ``array.array``) mean ``"1"`` and ``"0,1"``; a negative number stays
    in the text, for :func:`parse_cpu_list` to name. Anything else is returned as it is,
    for the type check to judge.
    """
    def number(v):
        return isinstance(v, int) and not isinstance(v, bool)
    if number(value):
        return str(value)
    if isinstance(value, (list, tuple, array.array)) and len(value) and all(map(number, value)):
        return ','.join(map(str, value))
    return value


def format_cpu_list(cpus: Iterable[int]) -> str:
    """Return CPUs as a Linux CPU list, ranges folded: ``{0, 1, 2, 5}`` gives ``"0-2,5"``."""
    runs: list[list[int]] = []
    for cpu in sorted(set(cpus)):
        if runs and cpu == runs[-1][-1] + 1:
            runs[-1].append(cpu)
        else:
            runs.append([cpu])
    return ','.join(str(r[0]) if len(r) == 1 else f'{r[0]}-{r[-1]}' for r in runs)


def layout(available: Iterable[int], mode: str) -> dict[str, str]:
    """Return ``{'loop': cpus, 'other': cpus}`` as CPU lists, or ``{}`` for no pinning.

    ``available`` is the CPUs the run may use (``os.sched_getaffinity(0)``). ``"split"``
    needs two CPUs or more; with fewer it pins nothing.
    """
    if mode not in LAYOUTS:
        raise ValueError(f'unknown CPU layout {mode!r} (expected one of: {", ".join(LAYOUTS)})')
    cpus = sorted(set(available))
    if mode == 'none' or len(cpus) < 2:
        return {}
    return {'loop': format_cpu_list(cpus[:1]), 'other': format_cpu_list(cpus[1:])}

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

"""Fault-injection scenarios and the per-message fault logic (pure: no rclpy, no clock).

A scenario YAML (docs/faults.md) lists topic faults (drop, delay, duplicate, corrupt,
freeze), applied by ``fault_node`` to a contract topic between two simulation times, and
node faults (kill, restart), applied by ``gear-hil run`` at a simulation time::

    seed: 0
    faults:
      - {topic: /gear/nose/strut, action: drop, start_s: 2.0, end_s: 3.0}
      - {node: pid_nose, action: kill, at_s: 4.0}

:meth:`Scenario.from_yaml` validates everything and raises one-line
:class:`gear_hil.base.errors.ScenarioError` naming file, entry and field.
:class:`TopicInjector` decides, message by message, what happens to one topic's stream;
the time base is the message's header stamp (simulation time), the delay is wall time.
"""

from __future__ import annotations

from dataclasses import dataclass, field as dc_field
import math
from pathlib import Path
import struct
from typing import Any, Mapping

from gear_hil.base.errors import ScenarioError
from gear_hil.base.gears import GEARS
from gear_hil.contract.topics import (AIRFRAME_STATE, CONTROLLER_STATE_TOPICS, DIAGNOSTICS,
                                      imu_topic, IMU_TOPICS, RUNWAY, strut_topic, TOPICS,
                                      valve_topic)
import numpy as np

__all__ = ['CENTRAL', 'FAULT_PREFIX', 'IMU_FIELDS', 'MAX_TIME_S', 'NODES', 'NODE_ACTIONS',
           'TOPIC_ACTIONS', 'Decision', 'FaultEvent', 'NodeFault', 'Scenario', 'TopicFault',
           'TopicInjector', 'apply_corrupt', 'in_topic', 'publishers', 'remaps_for', 'restamp',
           'run_nodes', 'run_problem']

#: The relay's input topics: ``/fault_injection/in`` + the contract topic.
FAULT_PREFIX = '/fault_injection/in'
TOPIC_ACTIONS = ('drop', 'delay', 'duplicate', 'corrupt', 'freeze')
NODE_ACTIONS = ('kill', 'restart')
#: The process of ``gear-hil run`` that runs a centralised law (in place of the pid_node).
CENTRAL = 'central_controller'
#: Every process a ``gear-hil run`` may have (:func:`run_nodes`: those of one run).
NODES = ('runway_node', 'plant_node', *(f'pid_{g}' for g in GEARS), CENTRAL, 'recorder_node')
#: The JointState fields the contract fills on each JointState topic (docs/interfaces.md).
JOINT_FIELDS: dict[str, tuple[str, ...]] = {
    RUNWAY: ('position', 'velocity'),
    AIRFRAME_STATE: ('position', 'velocity'),
    **{strut_topic(g): ('position', 'velocity', 'effort') for g in GEARS},
    **{valve_topic(g): ('position',) for g in GEARS},
}
#: The fields corrupt writes on each airframe IMU topic (sensor_msgs/Imu, contract v1.1).
IMU_FIELDS: dict[str, tuple[str, ...]] = {imu_topic(g): ('linear_acceleration',)
                                          for g in GEARS}
_PROBABILISTIC = ('drop', 'duplicate', 'corrupt')
_TOPIC_KEYS = {'topic', 'action', 'start_s', 'end_s', 'probability', 'delay_s', 'field',
               'value'}
#: Keys each action accepts besides topic, action, start_s and end_s.
_EXTRA_KEYS = {'drop': {'probability'}, 'duplicate': {'probability'}, 'freeze': set(),
               'delay': {'delay_s'}, 'corrupt': {'probability', 'field', 'value'}}
_NODE_KEYS = {'node', 'action', 'at_s'}
#: Largest start_s, end_s, delay_s and at_s (s): the longest run (SimConfig.duration_s's
#: maximum in gear_hil/sim/simulate.py); every time then converts to int64 nanoseconds.
MAX_TIME_S = 1e7


#: Topics no fault can hit: the loop reads neither (a controller's state is its output for
#: people and the recorder, contract v1.2).
_UNFAULTABLE = (DIAGNOSTICS, *CONTROLLER_STATE_TOPICS)


def in_topic(topic: str) -> str:
    """Return the relay's input topic of ``topic``, e.g. /fault_injection/in/gear/nose/strut."""
    return FAULT_PREFIX + topic


def run_nodes(central: bool = False) -> tuple[str, ...]:
    """Return the processes of one ``gear-hil run``: three pid_node, or the central one."""
    laws = (CENTRAL,) if central else tuple(f'pid_{g}' for g in GEARS)
    return tuple(n for n in NODES if n in laws or not (n == CENTRAL or n.startswith('pid_')))


def run_problem(scenario: Scenario, central: bool, imu: bool, law: str) -> str | None:
    """Return why ``scenario`` cannot run on a ``gear-hil run`` of this shape, or None.

    ``central``: the law is centralised (one controller process); ``imu``: the plant
    publishes the airframe IMU (the law needs it); ``law`` names the law in the message.
    """
    names = run_nodes(central)
    stranger = [f.node for f in scenario.node_faults if f.node not in names]
    if stranger:
        return (f'{stranger[0]} is not a process of this run (law {law}: '
                f'{", ".join(names)})')
    unpublished = [t for t in scenario.faulted_topics() if t in IMU_TOPICS and not imu]
    if unpublished:
        return (f'{unpublished[0]} is not published in this run: the law {law} does not need '
                'the airframe IMU')
    return None


def publishers(central: bool = False) -> dict[str, str]:
    """Return contract topic -> the ``gear-hil run`` process that publishes it.

    ``central``: the run's law is centralised, so one process publishes the three valve
    commands. The airframe IMU topics are the plant's (when it publishes them).
    """
    out = {RUNWAY: 'runway_node'}
    for topic in ('/clock', AIRFRAME_STATE, '/airframe/accel', *map(strut_topic, GEARS),
                  *map(imu_topic, GEARS)):
        out[topic] = 'plant_node'
    out.update({valve_topic(g): CENTRAL if central else f'pid_{g}' for g in GEARS})
    return out


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f'expected a number, got {value!r}', field=name)
    value = float(value)
    if not math.isfinite(value):
        raise ScenarioError(f'must be finite, got {value!r}', field=name)
    return value


def _time(value: Any, name: str) -> float:
    value = _number(value, name)
    if not value <= MAX_TIME_S:
        raise ScenarioError(f'must be <= {MAX_TIME_S:g} s (the longest run), got {value:g}',
                            field=name)
    return value


def _strings(values: Mapping[str, Any], keys: tuple[str, ...]) -> None:
    """Raise unless each of ``keys`` present in ``values`` is a string."""
    for key in keys:
        if key in values and not isinstance(values[key], str):
            raise ScenarioError(f'expected a string, got {values[key]!r}', field=key)


def _one_of(value: str, allowed, what: str, field: str) -> None:
    """Raise unless ``value`` is one of ``allowed`` (``what`` names it in the message)."""
    if value not in allowed:
        raise ScenarioError(f'unknown {what} {value!r} (expected one of '
                            f'{", ".join(allowed)})', field=field)


def _corrupt_value(value: Any) -> float:
    if isinstance(value, str) and value.strip().lower() in ('nan', 'inf', '+inf', '-inf'):
        return float(value.strip().lower())
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f'expected nan, inf, -inf or a number, got {value!r}',
                            field='value')
    return float(value)


@dataclass(frozen=True)
class TopicFault:
    """One fault on one contract topic, active for stamps in [start_s, end_s).

    ``end_s`` None: until the end of the run. ``probability``: share of the window's
    messages hit (drop, duplicate, corrupt). ``delay_s``: wall-clock delay (delay).
    ``field``/``value``: what corrupt writes into every element of that JointState field
    (None for the other actions). Equality follows float rules: a NaN value never equals.
    """

    topic: str
    action: str
    start_s: float
    end_s: float | None = None
    probability: float = 1.0
    delay_s: float = 0.0
    field: str = ''
    value: float | None = None

    def __post_init__(self) -> None:
        _strings(vars(self), ('topic', 'action', 'field'))
        if self.topic not in TOPICS or self.topic in _UNFAULTABLE:
            names = ', '.join(t for t in TOPICS if t not in _UNFAULTABLE)
            raise ScenarioError(f'unknown or unfaultable topic {self.topic!r} (expected one '
                                f'of {names})', field='topic')
        _one_of(self.action, TOPIC_ACTIONS, 'topic action', 'action')
        object.__setattr__(self, 'start_s', _time(self.start_s, 'start_s'))
        if self.start_s < 0.0:
            raise ScenarioError(f'must be >= 0, got {self.start_s!r}', field='start_s')
        if self.end_s is not None:
            object.__setattr__(self, 'end_s', _time(self.end_s, 'end_s'))
            if not self.end_s > self.start_s:
                raise ScenarioError(f'must be > start_s ({self.start_s:g}), got '
                                    f'{self.end_s:g}', field='end_s')
        p = _number(self.probability, 'probability')
        if not 0.0 <= p <= 1.0:
            raise ScenarioError(f'must be within [0, 1], got {p:g}', field='probability')
        object.__setattr__(self, 'probability', p)
        d = _time(self.delay_s, 'delay_s')
        if self.action == 'delay' and not d > 0.0:
            raise ScenarioError(f'must be > 0, got {d:g}', field='delay_s')
        object.__setattr__(self, 'delay_s', d)
        if self.action != 'corrupt' and (self.field or self.value is not None):
            raise ScenarioError(f'field and value apply to corrupt only, not {self.action}',
                                field='field' if self.field else 'value')
        if self.action != 'delay' and d != 0.0:
            raise ScenarioError(f'applies to delay only, not {self.action}', field='delay_s')
        if self.action not in _PROBABILISTIC and p != 1.0:
            raise ScenarioError(f'applies to drop, duplicate and corrupt only, not '
                                f'{self.action}', field='probability')
        if self.action == 'corrupt':
            fields = JOINT_FIELDS.get(self.topic) or IMU_FIELDS.get(self.topic)
            if fields is None:
                raise ScenarioError(f'corrupt applies to JointState and Imu topics only; '
                                    f'{self.topic} is {TOPICS[self.topic]}', field='action')
            if self.field not in fields:
                raise ScenarioError(f'{self.topic} carries {", ".join(fields)}; got '
                                    f'{self.field!r}', field='field')
            object.__setattr__(self, 'value', _corrupt_value(self.value))

    @property
    def start_ns(self) -> int:
        """Start of the window, in stamp nanoseconds."""
        return int(round(self.start_s * 1e9))

    @property
    def end_ns(self) -> int | None:
        """End of the window (exclusive) in stamp nanoseconds; None: open."""
        return None if self.end_s is None else int(round(self.end_s * 1e9))

    def active(self, stamp_ns: int) -> bool:
        """Return True if a message stamped ``stamp_ns`` is inside the window."""
        end = self.end_ns
        return self.start_ns <= stamp_ns and (end is None or stamp_ns < end)

    def label(self) -> str:
        """Return e.g. ``drop /gear/nose/strut``."""
        return f'{self.action} {self.topic}'

    def to_dict(self) -> dict[str, Any]:
        """Return the fault as in the scenario YAML (only the keys of its action)."""
        out: dict[str, Any] = {'topic': self.topic, 'action': self.action,
                               'start_s': self.start_s}
        if self.end_s is not None:
            out['end_s'] = self.end_s
        for key in sorted(_EXTRA_KEYS[self.action]):
            value = getattr(self, key)
            out[key] = str(value) if key == 'value' and not math.isfinite(value) else value
        return out


@dataclass(frozen=True)
class NodeFault:
    """Kill (SIGKILL) or restart one ``gear-hil run`` process at simulation time ``at_s``."""

    node: str
    action: str
    at_s: float

    def __post_init__(self) -> None:
        _strings(vars(self), ('node', 'action'))
        _one_of(self.node, NODES, 'node', 'node')
        _one_of(self.action, NODE_ACTIONS, 'node action', 'action')
        object.__setattr__(self, 'at_s', _time(self.at_s, 'at_s'))
        if self.at_s < 0.0:
            raise ScenarioError(f'must be >= 0, got {self.at_s!r}', field='at_s')

    def to_dict(self) -> dict[str, Any]:
        """Return the fault as in the scenario YAML."""
        return {'node': self.node, 'action': self.action, 'at_s': self.at_s}


def _entry(raw: Any) -> TopicFault | NodeFault:
    if not isinstance(raw, Mapping):
        raise ScenarioError(f'expected a mapping with topic or node, got {raw!r}')
    if ('topic' in raw) == ('node' in raw):
        raise ScenarioError('an entry names exactly one of topic or node')
    if 'action' not in raw:
        raise ScenarioError('missing key', field='action')
    _strings(raw, ('topic', 'node', 'action', 'field'))
    if 'node' in raw:
        for key in raw:
            if key not in _NODE_KEYS:
                raise ScenarioError('unknown key for a node fault', field=str(key))
        if 'at_s' not in raw:
            raise ScenarioError('missing key', field='at_s')
        return NodeFault(node=raw['node'], action=raw['action'], at_s=raw['at_s'])
    for key in raw:
        if key not in _TOPIC_KEYS:
            raise ScenarioError('unknown key for a topic fault', field=str(key))
    action = raw['action']
    _one_of(action, TOPIC_ACTIONS, 'topic action', 'action')
    for key in raw:
        if key in _TOPIC_KEYS - {'topic', 'action', 'start_s', 'end_s'} \
                and key not in _EXTRA_KEYS[action]:
            raise ScenarioError(f'does not apply to {action}', field=str(key))
    needed = {'delay': ('delay_s',), 'corrupt': ('field', 'value')}.get(action, ())
    for key in ('start_s', *needed):
        if key not in raw:
            raise ScenarioError('missing key', field=key)
    return TopicFault(**{str(k): v for k, v in raw.items()})


@dataclass(frozen=True)
class Scenario:
    """A validated fault-injection scenario: topic faults, node faults and a seed."""

    topic_faults: tuple[TopicFault, ...] = ()
    node_faults: tuple[NodeFault, ...] = ()
    seed: int = 0
    path: str = dc_field(default='', compare=False)

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError(f'expected an integer >= 0, got {self.seed!r}', self.path,
                                field='seed')

    @classmethod
    def from_mapping(cls, data: Any, path: str = '') -> Scenario:
        """Build a scenario from the loaded YAML ``data``; ``path`` names it in errors."""
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ScenarioError('expected a mapping with seed and faults at the top level',
                                path)
        for key in data:
            if key not in ('seed', 'faults'):
                raise ScenarioError('unknown key (expected seed, faults)', path,
                                    field=str(key))
        entries = data.get('faults') or []
        if not isinstance(entries, list):
            raise ScenarioError(f'expected a list of faults, got {entries!r}', path,
                                field='faults')
        topic_faults, node_faults = [], []
        for i, raw in enumerate(entries):
            try:
                fault = _entry(raw)
            except ScenarioError as exc:
                raise ScenarioError(exc.message, path, i, exc.field) from None
            (node_faults if isinstance(fault, NodeFault) else topic_faults).append(fault)
        return cls(tuple(topic_faults), tuple(node_faults), data.get('seed', 0), path)

    @classmethod
    def from_yaml(cls, path: str | Path) -> Scenario:
        """Read and validate a scenario YAML file."""
        from gear_hil.base.params import read_yaml

        data = read_yaml(path, 'scenario', lambda message: ScenarioError(message, str(path)))
        return cls.from_mapping(data, str(path))

    def faulted_topics(self) -> tuple[str, ...]:
        """Return the topics with at least one fault, in contract order."""
        hit = {f.topic for f in self.topic_faults}
        return tuple(t for t in TOPICS if t in hit)

    def faults_of(self, topic: str) -> tuple[tuple[int, TopicFault], ...]:
        """Return (index in topic_faults, fault) of every fault on ``topic``."""
        return tuple((i, f) for i, f in enumerate(self.topic_faults) if f.topic == topic)

    def to_dict(self) -> dict[str, Any]:
        """Return the scenario as YAML/JSON-ready data (topic faults, then node faults)."""
        return {'seed': self.seed, 'faults': [f.to_dict() for f in self.topic_faults]
                + [f.to_dict() for f in self.node_faults]}


def remaps_for(scenario: Scenario, central: bool = False) -> dict[str, list[str]]:
    """Return the ROS arguments each ``gear-hil run`` process needs for ``scenario``.

    Every faulted topic's publisher is remapped to the relay's input topic, so consumers
    and the recorder see fault_node's output. Each list goes after ``--ros-args``, e.g.
    ``['-r', '/gear/nose/strut:=/fault_injection/in/gear/nose/strut']``; every process of
    the run (:func:`run_nodes` of ``central``) has an entry (empty: nothing to remap).
    """
    owner = publishers(central)
    out: dict[str, list[str]] = {name: [] for name in run_nodes(central)}
    for topic in scenario.faulted_topics():
        out[owner[topic]] += ['-r', f'{topic}:={in_topic(topic)}']
    return out


def restamp(data: bytes, stamp_ns: int) -> bytes:
    """Return CDR ``data`` with its leading builtin_interfaces/Time set to ``stamp_ns``.

    Every contract type starts with that stamp (Header.stamp or Clock.clock), right after
    the 4-byte encapsulation header; the rest of the bytes is kept as is.
    """
    if len(data) < 12:
        raise ValueError(f'a CDR message with a stamp has >= 12 bytes, got {len(data)}')
    endian = '<' if data[1] & 1 else '>'
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return data[:4] + struct.pack(endian + 'iI', sec, nsec) + data[12:]


def apply_corrupt(arrays: Mapping[str, np.ndarray],
                  corrupt: tuple[tuple[str, float], ...]) -> dict[str, np.ndarray]:
    """Return copies of the JointState ``arrays`` with each (field, value) written in.

    Every element of the field takes the value (NaN, +-Inf or a number).
    """
    out = {k: np.array(v, dtype=float) for k, v in arrays.items()}
    for name, value in corrupt:
        if name not in out:
            raise ValueError(f'no field {name!r} to corrupt (have {", ".join(out)})')
        out[name][:] = value
    return out


@dataclass(frozen=True)
class FaultEvent:
    """A fault window started or ended (seen at the message stamped ``stamp_ns``)."""

    index: int
    fault: TopicFault
    what: str  # 'started' | 'ended'
    stamp_ns: int

    @property
    def message(self) -> str:
        """Return e.g. ``drop /gear/nose/strut started``."""
        return f'{self.fault.label()} {self.what}'


@dataclass(frozen=True)
class Decision:
    """What to do with one message.

    ``drop``: publish nothing. Else publish ``copies`` copies after ``delay_s`` (wall) of
    ``hold`` (freeze: the held message, to be restamped with ``stamp_ns``) or of the
    message itself, with ``corrupt`` ((field, value) pairs) written in. ``hit``: indices
    of the faults that acted on it; ``events``: windows that started or ended here.
    """

    stamp_ns: int
    drop: bool = False
    copies: int = 1
    delay_s: float = 0.0
    corrupt: tuple[tuple[str, float], ...] = ()
    hold: Any = None
    hit: tuple[int, ...] = ()
    events: tuple[FaultEvent, ...] = ()

    @property
    def passthrough(self) -> bool:
        """True when the message goes out unchanged, once, at once."""
        return (not self.drop and self.copies == 1 and self.delay_s == 0.0
                and not self.corrupt and self.hold is None)


@dataclass
class FaultCounter:
    """Messages of one fault: inside its window (``seen``) and acted on (``hit``)."""

    seen: int = 0
    hit: int = 0


class TopicInjector:
    """Applies the faults of one topic to its stream, one message at a time.

    Faults on the same topic compose in scenario order: any drop wins; freeze replaces
    the payload; corrupts are written in; delays add; each duplicate adds a copy. Every
    probabilistic fault draws from its own generator, seeded by (seed, fault index), once
    per message inside its window, so a fault's choices do not depend on other topics.

    Parameters
    ----------
    faults : sequence of (int, TopicFault)
        The topic's faults with their indices in the scenario (``Scenario.faults_of``).
    seed : int
        The scenario seed.

    """

    def __init__(self, faults, seed: int = 0):
        self.faults = tuple(faults)
        topics = {f.topic for _, f in self.faults}
        if len(topics) > 1:
            raise ValueError(f'one TopicInjector per topic, got {sorted(topics)}')
        self.rngs = {i: np.random.default_rng([seed, i]) for i, _ in self.faults}
        self.counters = {i: FaultCounter() for i, _ in self.faults}
        self.state = {i: 'pending' for i, _ in self.faults}  # pending | active | ended
        self.held: dict[int, Any] = {}
        self.last: Any = None

    def decide(self, stamp_ns: int, payload: Any = None) -> Decision:
        """Decide the fate of the message stamped ``stamp_ns`` carrying ``payload``.

        ``payload`` is opaque here (fault_node passes the serialized bytes); it is kept
        as the candidate for freeze faults that have not started yet.
        """
        drop, copies, delay, corrupt, hold = False, 1, 0.0, [], None
        hit, events = [], []
        for i, f in self.faults:
            active = f.active(stamp_ns)
            before = self.state[i]
            if active and before == 'pending':
                self.state[i] = 'active'
                events.append(FaultEvent(i, f, 'started', stamp_ns))
            elif not active and before != 'ended' and stamp_ns >= f.start_ns:
                if before == 'pending':  # the window held no message
                    events.append(FaultEvent(i, f, 'started', stamp_ns))
                self.state[i] = 'ended'
                events.append(FaultEvent(i, f, 'ended', stamp_ns))
            if not active:
                continue
            counter = self.counters[i]
            counter.seen += 1
            if f.action in _PROBABILISTIC:
                draw = self.rngs[i].random()
                if not draw < f.probability:
                    continue
            if f.action == 'drop':
                drop = True
            elif f.action == 'duplicate':
                copies += 1
            elif f.action == 'delay':
                delay += f.delay_s
            elif f.action == 'corrupt':
                corrupt.append((f.field, f.value))
            elif f.action == 'freeze':
                if i not in self.held:  # the last message received before the window;
                    # none at all: stuck at this first one
                    self.held[i] = self.last if self.last is not None else payload
                hold = self.held[i]
            counter.hit += 1
            hit.append(i)
        self.last = payload
        return Decision(stamp_ns, drop, copies, delay, tuple(corrupt), hold, tuple(hit),
                        tuple(events))

    def counts(self) -> dict[str, int]:
        """Return ``<index>.<action>.seen|hit`` -> count, for the diagnostics."""
        out = {}
        for i, f in self.faults:
            c = self.counters[i]
            out[f'{i}.{f.action} {f.topic}.seen'] = c.seen
            out[f'{i}.{f.action} {f.topic}.hit'] = c.hit
        return out

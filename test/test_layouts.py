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

"""The shipped plot layouts (config/layouts/) name only what the contract's messages carry.

Each topic a layout names is a contract topic, and each field is resolved on a message of
that topic as the stack sends it (the contract's own encoder, read back by rclpy), so an
index past a filled array or a joint the topic does not carry fails too. PlotJuggler names
a series as its ROS 2 parser does (JointState: ``/topic/<joint>/<field>``; DiagnosticArray:
``/topic/<hardware_id>/<status name>/<key>``; other types: ``/topic/<field>/<field>``),
Foxglove by message path (``/topic.field[0]``, ``/topic.list[:]{field=="value"}.field``).
"""

import importlib
import json
from pathlib import Path
import re
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYOUTS = ROOT / 'config' / 'layouts'
PLOTJUGGLER = LAYOUTS / 'gear_hil.plotjuggler.xml'
FOXGLOVE = LAYOUTS / 'gear_hil.foxglove.json'


@pytest.fixture(scope='module')
def sent():
    """Return {topic: a message of it as the stack sends it}, every contract topic."""
    from gear_control.pid import PID_TERMS
    from gear_hil.contract import messages as itf
    from gear_hil.nodes.telemetry import TimingTelemetry
    from gear_sim.node import PlantNode
    from rclpy.serialization import deserialize_message

    out = {}
    for topic, raw in itf.RAW.items():
        values = (0.5,) if topic in itf.IMU_TOPICS else (0.5,) * raw.layout.count
        out[topic] = deserialize_message(raw.encode(1_000_000, values), raw.msg_type)
    for gear in itf.GEARS:  # the PID's controller state (contract v1.2)
        names = (*PID_TERMS, 'command_m', 'safe_position')
        raw = itf.controller_state_raw(gear, names)
        out[raw.topic] = deserialize_message(raw.encode(1_000_000, (0.5,) * len(names)),
                                             raw.msg_type)
    telemetry = TimingTelemetry(0.002)  # a real-time plant's status: timing from step 2 on
    for k in range(3):
        telemetry.tick(0.002 * k)
        telemetry.add_command_age(1)
    out[itf.DIAGNOSTICS] = itf.diagnostics_msg(  # as plant_node names its status
        0, itf.status_name(PlantNode.NODE_NAME, itf.PLANT_TASK), itf.OK, 'running',
        telemetry.summary(), itf.PLANT_HARDWARE)
    assert set(out) == set(itf.TOPICS)
    return out


def _topic_of(name: str, sep: str) -> tuple[str, str]:
    """Split ``name`` into the longest contract topic it starts with and the rest."""
    from gear_hil.contract.topics import TOPICS

    topics = [t for t in TOPICS if name.startswith(t + sep)]
    assert topics, f'{name}: names no contract topic'
    topic = max(topics, key=len)
    return topic, name[len(topic) + len(sep):]


def _element_class(msg, field: str):
    """Return the message class of the elements of sequence ``field`` of ``msg``."""
    kind = msg.get_fields_and_field_types()[field]
    match = re.fullmatch(r'sequence<(\w+)/(\w+)>', kind)
    assert match, f'{field}: a sequence of {kind}, not of messages'
    return getattr(importlib.import_module(f'{match[1]}.msg'), match[2])


def _number(value, where: str) -> None:
    if isinstance(value, str):  # a diagnostic value: both tools plot a number written out
        float(value)
    else:
        assert isinstance(value, float), f'{where}: {type(value).__name__}, not a number'


def _plotjuggler_curves() -> list[str]:
    root = ET.parse(PLOTJUGGLER).getroot()
    assert root.tag == 'root' and root.find('tabbed_widget') is not None
    return [c.get('name') for c in root.iter('curve')]


def test_the_plotjuggler_layout_names_only_contract_fields(sent):
    curves = _plotjuggler_curves()
    assert len(curves) >= 20
    for name in curves:
        topic, rest = _topic_of(name, '/')
        msg = sent[topic]
        parts = rest.split('/')
        if type(msg).__name__ == 'JointState':
            joint, field = parts
            assert joint in msg.name, f'{name}: {topic} carries no joint {joint!r}'
            values = getattr(msg, field)
            assert len(values) == len(msg.name), f'{name}: {topic} leaves {field} empty'
        elif type(msg).__name__ == 'DiagnosticArray':
            hardware_id, status_name, key = parts
            status = [s for s in msg.status
                      if (s.hardware_id, s.name) == (hardware_id, status_name)]
            assert status, f'{name}: no status {status_name!r} of hardware {hardware_id!r}'
            values = {kv.key: kv.value for kv in status[0].values}
            assert key in values, f'{name}: {status_name} reports no {key!r}'
            _number(values[key], name)
        else:
            value = msg
            for part in parts:
                assert hasattr(value, part), f'{name}: no field {part!r}'
                value = getattr(value, part)
            _number(value, name)


_SEGMENT = re.compile(r'(\w+)(?:\[(-?\d+)\]|\[:\]\{(\w+)=="([^"]*)"\})?')


def _foxglove_paths(doc: dict) -> list[tuple[str, str]]:
    """Return (panel id, message path) of every path and topic the layout's panels name."""
    out = []
    for panel, config in doc['configById'].items():
        out += [(panel, p['value']) for p in config.get('paths', ())]
        if 'topicToRender' in config:
            out.append((panel, config['topicToRender']))
    return out


def _resolve(msg, path: str, where: str) -> None:
    """Walk ``path`` (``field``, ``field[i]``, ``list[:]{field=="value"}``) on ``msg``."""
    value = msg
    for segment in path.split('.'):
        match = _SEGMENT.fullmatch(segment)
        assert match, f'{where}: {segment!r} is no message path segment we check'
        field, index, key, wanted = match.groups()
        assert hasattr(value, field), f'{where}: no field {field!r}'
        parent, value = value, getattr(value, field)
        if index is not None:
            assert -len(value) <= int(index) < len(value), f'{where}: {field} has {len(value)}'
            value = value[int(index)]
        elif key is not None:
            assert hasattr(_element_class(parent, field)(), key), f'{where}: no field {key!r}'
            value = [v for v in value if getattr(v, key) == wanted]
            assert value, f'{where}: no {field} element with {key} == {wanted!r}'
            value = value[0]
    _number(value, where)


def test_the_foxglove_layout_names_only_contract_fields(sent):
    doc = json.loads(FOXGLOVE.read_text())
    assert {'configById', 'layout'} <= set(doc)
    named = _foxglove_paths(doc)
    assert len(named) >= 20
    for panel, path in named:
        if '.' not in path:  # a topic, for a diagnostics panel
            assert path in sent, f'{panel}: {path} is no contract topic'
            continue
        topic, rest = _topic_of(path, '.')
        _resolve(sent[topic], rest, f'{panel}: {path}')


def _mosaic_leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _mosaic_leaves(node['first']) + _mosaic_leaves(node['second'])


def test_the_layouts_show_the_same_views():
    # Every Foxglove panel is placed in a tab; both layouts have the same tabs.
    doc = json.loads(FOXGLOVE.read_text())
    tabs = doc['configById'][doc['layout']]['tabs']
    placed = [leaf for tab in tabs for leaf in _mosaic_leaves(tab['layout'])]
    assert sorted(placed + [doc['layout']]) == sorted(doc['configById'])
    pj_tabs = [t.get('tab_name') for t in ET.parse(PLOTJUGGLER).getroot().iter('Tab')]
    assert [t['title'] for t in tabs] == pj_tabs == ['fuselage', 'struts', 'runway', 'timing']
    # The same series in both: one Foxglove path per PlotJuggler curve.
    plotted = [p for panel, p in _foxglove_paths(doc) if panel.startswith('Plot!')]
    assert len(plotted) == len(set(plotted)) == len(_plotjuggler_curves())


def test_setup_installs_the_layouts():
    setup = (ROOT / 'setup.py').read_text()
    assert "'share/' + package_name + '/config/layouts'" in setup
    assert sorted(p.name for p in LAYOUTS.iterdir()) == [FOXGLOVE.name, PLOTJUGGLER.name]

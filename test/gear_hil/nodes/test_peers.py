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

"""Tests of gear_hil.nodes.peers: the peer gate follows rclpy's matched events over DDS."""

from gear_hil.contract import messages as itf
from gear_hil.nodes.peers import PeerGate
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks


def _gated(ros, name, **gate_args):
    """Return (node, gate, publisher on /clock watched by the gate, needing one reader)."""
    node = ros.peer(name)
    gate = PeerGate(node, **gate_args)
    pub = itf.publisher_factory(node, False)(itf.CLOCK, matched=gate.matched(itf.CLOCK))
    return node, gate, pub


def test_ready_only_once_a_matching_peer_appears_and_not_after_it_leaves(ros):
    _, gate, pub = _gated(ros, 'gate_owner')
    assert not gate.ready() and gate.missing() == [itf.CLOCK] and gate.count(itf.CLOCK) == 0
    peer = ros.peer('gate_peer')
    sub = itf.subscription_factory(peer, False)(itf.CLOCK, lambda m: None)
    assert ros.spin_until(gate.ready)
    assert gate.count(itf.CLOCK) == 1 == pub.get_subscription_count()
    assert gate.missing() == [] and gate.held  # no hold: held as soon as ready
    peer.destroy_subscription(sub)
    assert ros.spin_until(lambda: not gate.ready())
    assert gate.missing() == [itf.CLOCK] and gate.count(itf.CLOCK) == 0 and not gate.held


def test_a_peer_of_another_topic_does_not_count(ros):
    _, gate, _ = _gated(ros, 'gate_owner')
    peer = ros.peer('gate_peer')
    itf.subscription_factory(peer, False)(itf.RUNWAY, lambda m: None)
    clock = itf.subscription_factory(peer, False)(itf.CLOCK, lambda m: None,
                                                  matched=lambda info: None)
    assert ros.spin_until(gate.ready)
    assert gate.count(itf.CLOCK) == 1 and clock.get_publisher_count() == 1


def test_every_endpoint_needs_its_peers(ros):
    node, gate, _ = _gated(ros, 'gate_owner')
    gate.require(itf.CLOCK, 2)
    sub = itf.subscription_factory(node, False)(itf.RUNWAY, lambda m: None,
                                                matched=gate.matched(itf.RUNWAY))
    assert gate.missing() == [itf.CLOCK, itf.RUNWAY]
    peer = ros.peer('gate_peer')
    itf.subscription_factory(peer, False)(itf.CLOCK, lambda m: None)
    itf.publisher_factory(peer, False)(itf.RUNWAY)
    assert ros.spin_until(lambda: gate.missing() == [itf.CLOCK])  # one reader of two
    assert gate.count(itf.CLOCK) == 1 and sub.get_publisher_count() == 1
    other = ros.peer('gate_peer_2')
    itf.subscription_factory(other, False)(itf.CLOCK, lambda m: None)
    assert ros.spin_until(gate.ready)
    assert gate.count(itf.CLOCK) == 2


def test_on_ready_runs_once_the_gate_held_and_a_break_starts_the_hold_again(ros):
    calls = []
    _, gate, _ = _gated(ros, 'gate_owner', hold_s=1.0, on_ready=lambda: calls.append(1))
    peer = ros.peer('gate_peer')
    sub = itf.subscription_factory(peer, False)(itf.CLOCK, lambda m: None)
    assert ros.spin_until(gate.ready)
    assert not gate.held and calls == []  # ready, but not for the hold yet
    peer.destroy_subscription(sub)
    assert ros.spin_until(lambda: not gate.ready())
    itf.subscription_factory(peer, False)(itf.CLOCK, lambda m: None)
    assert ros.spin_until(lambda: gate.held)
    assert calls == [1] and gate.ready()
    assert not ros.spin_until(lambda: len(calls) > 1, 1.5)  # once per hold


def test_wait_spins_until_held_or_gives_up_naming_what_is_missing(ros):
    _, gate, _ = _gated(ros, 'gate_owner', hold_s=0.2)
    assert not gate.wait(ros.executor, 0.3)
    assert gate.missing() == [itf.CLOCK]
    peer = ros.peer('gate_peer')
    itf.subscription_factory(peer, False)(itf.CLOCK, lambda m: None)
    assert gate.wait(ros.executor, 10.0)
    assert gate.held and gate.missing() == []


def test_a_condition_is_counted_like_an_endpoint():
    calls = []
    gate = PeerGate(on_ready=lambda: calls.append(1))
    gate.require('recorder ready', 1)
    assert not gate.ready() and gate.missing() == ['recorder ready'] and calls == []
    gate.update('recorder ready', 1)
    assert gate.ready() and gate.held and calls == [1]
    gate.update('recorder ready', 1)
    assert calls == [1]  # no change: no second call
    gate.require('nothing', 0)
    assert gate.ready() and gate.missing() == []


def test_event_callbacks_keep_rclpys_defaults_and_add_the_matched_event():
    gate = PeerGate()
    pub, sub = gate.publisher_events('/a'), gate.subscription_events('/b')
    assert isinstance(pub, PublisherEventCallbacks) and pub.use_default_callbacks
    assert isinstance(sub, SubscriptionEventCallbacks) and sub.use_default_callbacks
    assert pub.matched is not None and sub.matched is not None
    assert gate.missing() == ['/a', '/b']

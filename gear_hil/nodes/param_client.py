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

"""The parameter client of ``gear-hil param``: ``ros2 param list|get|set`` without ros2cli.

It runs in the CLI's process (rclpy starts here, on the domain given) and talks to a node's
standard parameter services through rclpy's :class:`~rclpy.parameter_client.AsyncParameterClient`,
so it works against any ROS 2 node, and ``ros2 param`` works against ours. Values are
parsed as ``ros2 param set`` parses them (a YAML scalar or list, rclpy's
``get_parameter_value``), then fitted to the parameter's declared type where that loses
nothing: ``1`` for a double is 1.0, ``5.8e9`` (a string to YAML 1.1) a double. Text YAML
cannot read (``@1``, ``a: b: c``, a ``!!python/...`` tag) or reads as no parameter type (a
mapping, a date, null) is the string as typed, as rclpy takes text its YAML parser
refuses; the node then refuses a string where it wants a number. ``set`` with several
names and values sends them in one request (``set_parameters_atomically``): all are
taken or none. Every problem raises :class:`~gear_hil.base.errors.CommandLineError` with
one line: no such node within the timeout, no such parameter, read-only, an integer
beyond 64 bits, or the node's own reason for refusing.
"""

from __future__ import annotations

import os
import time
from typing import Sequence

from gear_hil.base.errors import CommandLineError

#: ros2 param get's wording of each parameter type.
_TYPE_WORDS = {1: 'Boolean', 2: 'Integer', 3: 'Double', 4: 'String', 5: 'Byte values',
               6: 'Boolean values', 7: 'Integer values', 8: 'Double values',
               9: 'String values'}


#: The range of a ROS integer parameter (int64).
_INT64 = (-2 ** 63, 2 ** 63 - 1)


def parse_value(name: str, text: str):
    """Return ``text`` as a ParameterValue, as ``ros2 param set`` would (see the module doc).

    Raises
    ------
    CommandLineError
        An integer (or an integer in a list) beyond the int64 of a ROS parameter.

    """
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rclpy.parameter import get_parameter_value
    import yaml

    try:
        loaded = yaml.safe_load(text)
    except yaml.YAMLError:  # rclpy catches only its ParserError: the text, as it does then
        loaded = None
    if loaded is None or not isinstance(loaded, (bool, int, float, str, list)):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=text)
    items = loaded if isinstance(loaded, list) else [loaded]
    if any(type(v) is int and not _INT64[0] <= v <= _INT64[1] for v in items):
        raise CommandLineError(f'{name} = {text}: an integer beyond the 64 bits of a ROS '
                               'parameter')
    return get_parameter_value(text)


def _fit(value, declared_type: int):
    """Return ``value`` (a ParameterValue) as the declared type when that loses nothing."""
    from gear_hil.base.params import YAML_1_2_FLOAT
    from rcl_interfaces.msg import ParameterType, ParameterValue

    if declared_type != ParameterType.PARAMETER_DOUBLE:
        return value
    if value.type == ParameterType.PARAMETER_INTEGER:
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                              double_value=float(value.integer_value))
    if value.type == ParameterType.PARAMETER_STRING and YAML_1_2_FLOAT.match(value.string_value):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                              double_value=float(value.string_value.replace('_', '')))
    return value


class _Session:
    """One rclpy context with a node and a parameter client of the remote node."""

    def __init__(self, target: str, domain_id: int | None, timeout_s: float):
        from gear_hil.base.errors import ParameterError
        from gear_hil.nodes.runner import check_startup, default_to_localhost, lean
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        if domain_id is not None:
            os.environ['ROS_DOMAIN_ID'] = str(domain_id)
        try:
            check_startup([])
        except ParameterError as exc:
            raise CommandLineError(str(exc)) from None
        default_to_localhost()
        self.target = target if target.startswith('/') else f'/{target}'
        self.timeout_s = timeout_s
        self.ctx = rclpy.Context()
        # Python's SIGINT (KeyboardInterrupt: the CLI's exit 130), as gear-hil replay.
        rclpy.init(context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node(f'gear_hil_param_{os.getpid()}', context=self.ctx, **lean({}))
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def connect(self):
        """Return the target's parameter client once the node and its services are up."""
        from rclpy.parameter_client import AsyncParameterClient

        end = time.monotonic() + self.timeout_s
        domain = os.environ.get('ROS_DOMAIN_ID', '0')
        while not self._found():
            if time.monotonic() > end:
                raise CommandLineError(f'unknown node {self.target}: not found in ROS domain '
                                       f'{domain} within {self.timeout_s:g} s')
            self.executor.spin_once(timeout_sec=0.05)
        client = AsyncParameterClient(self.node, self.target)
        while not client.services_are_ready():
            if time.monotonic() > end:
                raise CommandLineError(f'node {self.target} offers no parameter services '
                                       f'(within {self.timeout_s:g} s)')
            self.executor.spin_once(timeout_sec=0.05)
        return client

    def _found(self) -> bool:
        names = self.node.get_node_names_and_namespaces()
        return any((ns.rstrip('/') + '/' + n) == self.target for n, ns in names)

    def wait(self, future):
        """Return the future's result (CommandLineError when the node does not answer)."""
        self.executor.spin_until_future_complete(future, timeout_sec=self.timeout_s)
        if not future.done() or future.result() is None:
            raise CommandLineError(f'node {self.target} did not answer within '
                                   f'{self.timeout_s:g} s')
        return future.result()

    def close(self) -> None:
        """Destroy the node, shut the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.ctx.try_shutdown()


def _describe(session, client, name: str):
    descriptors = session.wait(client.describe_parameters([name])).descriptors
    types = session.wait(client.get_parameter_types([name])).types
    if not types or types[0] == 0:  # PARAMETER_NOT_SET: not declared
        raise CommandLineError(f'unknown parameter {name} of node {session.target}')
    return descriptors[0], types[0]


def param(verb: str, target: str, args: Sequence[str] = (), domain_id: int | None = None,
          timeout_s: float = 5.0, writable_only: bool = False) -> list[str]:
    """Run ``verb`` (``list``, ``get``, ``set``) against node ``target``; return the lines.

    ``args``: none (``list``), ``NAME`` (``get``), ``NAME VALUE [NAME VALUE ...]`` (``set``:
    one request, all or none).

    Raises
    ------
    CommandLineError
        One line: the node not found within ``timeout_s``, an unknown or read-only
        parameter, a value no parameter can hold, or the node's reason for refusing.

    """
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rclpy.parameter import parameter_value_to_python

    pairs = list(zip(args[::2], args[1::2])) if verb == 'set' else []
    values = [parse_value(name, text) for name, text in pairs]  # before any DDS: bad input
    session = _Session(target, domain_id, timeout_s)
    try:
        client = session.connect()
        if verb == 'list':
            names = sorted(session.wait(client.list_parameters()).result.names)
            if writable_only:
                descriptors = session.wait(client.describe_parameters(names)).descriptors
                names = [d.name for d in descriptors if not d.read_only]
            return [f'  {n}' for n in names]
        if verb == 'get':
            _describe(session, client, args[0])
            got = session.wait(client.get_parameters([args[0]])).values[0]
            return [f'{_TYPE_WORDS.get(got.type, "Value")} value is: '
                    f'{parameter_value_to_python(got)}']
        msgs = []
        for (name, _), value in zip(pairs, values):
            descriptor, declared = _describe(session, client, name)
            if descriptor.read_only:
                raise CommandLineError(f'parameter {name} of node {session.target} is '
                                       'read-only')
            msgs.append(ParameterMsg(name=name, value=_fit(value, declared)))
        if len(msgs) == 1:
            result = session.wait(client.set_parameters(msgs)).results[0]
        else:
            result = session.wait(client.set_parameters_atomically(msgs)).result
        if not result.successful:
            if len(pairs) == 1:
                name, value = pairs[0]
                reason = result.reason.removeprefix(f'{name}: ')  # ours name it already
                raise CommandLineError(f'node {session.target} refused {name} = {value}: '
                                       f'{reason}')
            given = ', '.join(f'{n} = {v}' for n, v in pairs)
            raise CommandLineError(f'node {session.target} refused the set ({given}), none '
                                   f'taken: {result.reason}')
        return ['Set parameter successful']
    finally:
        session.close()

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


"""A controller node's control law, from its ROS parameters (docs/controllers.md).

``controller`` (read-only, default ``pid``) names the law as ``gear-hil simulate
--controller`` takes it: a built-in name, ``module:Class`` or an installed entry point.
The PID's parameters are ``pid.*`` (:class:`~gear_hil.contract.node_params.PidNodeParams`),
as they always were; another law's are its ``Params`` fields under ``law.``, each gear's
defaults those of the law for that gear, declared with their types, ranges and units.
The law's live parameters (its ``LIVE``, gear_control.live) are declared writable;
gear_hil.nodes.live_params serves them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from gear_control.errors import LawError
from gear_control.laws import load_law
from gear_control.live import live_fields, spec_live_fields
from gear_control.params import ControllerParams
from gear_control.pid import PidLaw
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import Params
from gear_hil.contract.node_params import ControllerNodeParams, PidNodeParams
from gear_hil.contract.ros_params import declare_params
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

#: The prefix of a law's parameters other than the PID's.
LAW_PREFIX = 'law.'


@dataclass(frozen=True)
class NodeLaw:
    """What a controller node runs: the law's name, the node's parameters, the law."""

    name: str
    cfg: ControllerNodeParams
    law: Any
    law_params: Params
    limit_m: float
    #: The ROS prefix of ``law_params`` (``pid.`` or ``law.``) and its live fields
    #: (writable; gear_control.live), which ``to_law`` turns into what the law's
    #: ``retune`` takes; ``limit_field``: the field that is also the command limit.
    prefix: str = LAW_PREFIX
    live: tuple[str, ...] = ()
    to_law: Callable[[Params], Any] | None = None
    limit_field: str | None = None


def _controller_name(node: Node, default: str) -> str:
    return node.declare_parameter('controller', default, ParameterDescriptor(
        description="control law: pid (the paper's), skyhook, compensated-skyhook, lqr, "
        'module:Class or an installed entry point (docs/controllers.md)',
        read_only=True)).value


def declare_central_law(node: Node, default: str = 'lqr') -> NodeLaw:
    """Declare ``controller`` and the law's parameters for the three gears; build it once.

    The law is its bank on arrays of shape (3,) (``LawSpec.bank``): a centralised law
    itself, or any law's three gears stepped together. Its parameters are the law's
    three-gear type under ``law.`` (``law.nose.damping_fraction`` for a law of one gear,
    ``law.use_imu`` for a centralised one).

    Raises
    ------
    ParameterError
        One line: an unknown law or a bad parameter.

    """
    return _declare(node, _controller_name(node, default), lambda spec: spec.params(),
                    lambda spec, params, dt_s: spec.bank(params, dt_s, None),
                    spec_live_fields, lambda spec: None if spec.centralised else spec.per_gear)


def declare_law(node: Node, gear: str) -> NodeLaw:
    """Declare ``controller``, the node's parameters and the law's; build the law.

    Raises
    ------
    ParameterError
        One line: an unknown law or a bad parameter.

    """
    name = _controller_name(node, 'pid')
    if name == 'pid':
        live = live_fields(PidLaw)
        cfg = declare_params(node, PidNodeParams,
                             defaults=PidNodeParams(pid=getattr(ControllerParams(), gear)),
                             writable={f'pid.{f}' for f in live})
        return NodeLaw(name, cfg, PidLaw(cfg.pid, cfg.dt_s), cfg.pid, cfg.pid.output_limit_m,
                       'pid.', live, limit_field='output_limit_m')

    def one_gear(spec):
        if spec.centralised:
            raise LawError(f'{name!r} is centralised: one node runs it for the three gears '
                           f'(ros2 run gear_hil central_controller_node -p controller:={name})')
        return getattr(spec.params(), gear)
    return _declare(node, name, one_gear,
                    lambda spec, params, dt_s: spec.construct(params, dt_s, gear),
                    lambda spec: live_fields(spec.law_class), lambda spec: None)


def _declare(node: Node, name: str, defaults_of, build, live_of, to_law_of) -> NodeLaw:
    """Declare the node's and the law's parameters (``defaults_of(spec)``); ``build`` it.

    ``live_of(spec)``: the live fields, declared writable; ``to_law_of(spec)``: what turns
    the parameters into the argument of the law's ``retune`` (None: themselves).
    """
    cfg = declare_params(node, ControllerNodeParams, complete=False)
    try:
        spec = load_law(name)
        defaults = defaults_of(spec)
    except LawError as exc:
        raise ParameterError('controller', str(exc)) from None
    live = live_of(spec)
    law_params = declare_params(node, type(defaults), prefix=LAW_PREFIX, defaults=defaults,
                                writable=live)
    try:
        law = build(spec, law_params, cfg.dt_s)
    except LawError as exc:
        raise ParameterError('controller', str(exc)) from None
    return NodeLaw(name, cfg, law, law_params, cfg.command_limit_m, LAW_PREFIX, live,
                   to_law_of(spec))

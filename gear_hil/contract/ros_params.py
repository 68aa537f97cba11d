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

"""ROS parameters declared from the parameter dataclasses (rclpy side of gear_hil.base.params).

Every leaf of a :class:`gear_hil.base.params.Params` class becomes one ROS parameter with the
same dotted name, type, default, description (with unit) and range, read-only by default
(a law's live parameters are writable):
the single declaration serves the offline simulator, YAML files and the nodes alike.
"""

from __future__ import annotations

import math
from typing import Any, Collection

from gear_hil.base.errors import ParameterError
from gear_hil.base.params import (describe_values, from_mapping, INT64_MAX, INT64_MIN, nested,
                                  Params)
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node


def _descriptor(row: dict[str, Any], read_only: bool) -> ParameterDescriptor:
    unit = f' [{row["unit"]}]' if row.get('unit') else ''
    choices = f' (one of: {", ".join(map(str, row["choices"]))})' if row.get('choices') else ''
    d = ParameterDescriptor(description=f'{row["description"]}{unit}{choices}',
                            read_only=read_only, dynamic_typing=row.get('dynamic_typing', False))
    lo, hi = row.get('min'), row.get('max')
    if row['type'] == 'float' and (lo is not None or hi is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if lo is None else float(lo),
            to_value=math.inf if hi is None else float(hi), step=0.0)]
    elif row['type'] == 'int' and (lo is not None or hi is not None):
        # An open end is int64's (rcl_interfaces IntegerRange is int64), as from_mapping takes.
        d.integer_range = [IntegerRange(from_value=INT64_MIN if lo is None else int(lo),
                                        to_value=INT64_MAX if hi is None else int(hi), step=1)]
    return d


def declare_params(node: Node, cls: type[Params], prefix: str = '',
                   defaults: Params | None = None, read_only: bool = True,
                   complete: bool = True, writable: Collection[str] = ()) -> Params:
    """Declare every leaf of ``cls`` on ``node`` and return the validated values.

    The leaves named in ``writable`` (dotted, without ``prefix``: a law's live parameters,
    gear_control.live) are declared writable whatever ``read_only`` says.

    Raises :class:`ParameterError` (one line naming the parameter) on a wrong type or an
    out-of-range value, from rclpy's own checks or from the dataclass validation, and,
    when ``complete`` (the node declares nothing after this call: declare any other
    parameter before it), on a parameter given to the node (params file, ``-p``) that it
    never declared: a misspelt name is refused before the node acts on its parameters.
    """
    rows = describe_values(cls() if defaults is None else defaults)
    declared: dict[str, Any] = {}
    for row in rows:
        name = prefix + row['name']
        try:
            descriptor = _descriptor(row, read_only and row['name'] not in writable)
            declared[row['name']] = node.declare_parameter(name, row['default'],
                                                           descriptor).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            raise ParameterError(name, str(exc).splitlines()[0]) from None
    try:
        values = from_mapping(cls, nested(declared), base=defaults)
    except ParameterError as exc:
        raise ParameterError(prefix + exc.field, exc.reason) from None
    unknown = undeclared_overrides(node) if complete else []
    if unknown:
        raise ParameterError(unknown[0], 'unknown parameter (this node does not declare it; '
                             'check the name and the params-file section)')
    return values


def undeclared_overrides(node: Node) -> list[str]:
    """Return, sorted, the parameters given to ``node`` (params file, ``-p``) it never declared.

    rclpy ignores them silently; a misspelt name would otherwise leave the default in force.
    """
    given = getattr(node, '_parameter_overrides', {})  # rclpy keeps no public accessor
    return sorted(name for name in given if not node.has_parameter(name))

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

"""Exceptions of the interface contract, derived from the builtins."""

from __future__ import annotations

from gear_hil.base.errors import GearHilError


class LayoutError(GearHilError, ValueError):
    """Bytes that are not a topic's fixed CDR layout (another layout, or no CDR at all)."""


class BadSample(GearHilError, ValueError):
    """A message that breaks the contract: a bad sample, answered or dropped as documented.

    Attributes
    ----------
    stamp_ns : int or None
        Its stamp, when the bytes are a message of the topic's type whose names or lengths
        are wrong; None when they are no such message at all (nothing to answer).

    """

    def __init__(self, message: str, stamp_ns: int | None = None):
        super().__init__(message)
        self.stamp_ns = stamp_ns

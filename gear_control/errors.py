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

"""Exceptions raised by the gear_control core, derived from the builtins."""


class ControlError(Exception):
    """Base class of every gear_control error."""


class ShapeMismatchError(ControlError, ValueError):
    """An input array does not have the controller's state shape."""


class MeasurementError(ControlError, ValueError):
    """A measurement is not finite (NaN or infinite); the controller state is unchanged."""


class LawError(ControlError, ValueError):
    """A control law cannot be found, loaded or built (bad name, class or interface)."""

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

"""gear_bridge: a rig's hardware bridge for gear_hil (a template: copy, rename, fill in).

The lifecycle node (:mod:`gear_bridge.node`) speaks gear_hil's interface contract
(docs/interfaces.md, docs/hardware.md); the rig's own code is a :class:`Driver`
(:mod:`gear_bridge.driver`). :mod:`gear_bridge.core` holds the safety duties, without ROS.
"""

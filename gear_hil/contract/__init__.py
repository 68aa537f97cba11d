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

"""Interface contract v1: topic names and types, QoS, message <-> array conversion, node params.

:mod:`~gear_hil.contract.topics` and :mod:`~gear_hil.contract.node_params` are pure;
:mod:`~gear_hil.contract.messages` and :mod:`~gear_hil.contract.ros_params` use rclpy.
"""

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

"""The rclpy nodes and what every node shell shares: runner, peer gate, real-time helpers.

Importing it sets ``OPENBLAS_NUM_THREADS=1`` unless it is set (before numpy loads), as
``gear-hil run`` and the ``gear-hil`` command do (gear_hil.cli): a law designed in the
node's process (``lqr``'s Riccati equations) then comes out the same bits as offline.
"""

import os

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

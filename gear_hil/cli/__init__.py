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

"""The ``gear-hil`` command (no rclpy at import).

:mod:`~gear_hil.cli.main` builds the parser from its registry of verb modules, one per verb
(each with ``add_arguments(parser)`` and ``main(args)``); :mod:`~gear_hil.cli.api` holds what
the verbs share.

Importing it sets ``OPENBLAS_NUM_THREADS=1`` unless it is set (before numpy loads), as
``gear-hil run`` does for its nodes (gear_hil.stack.fastdds): OpenBLAS's rounding depends
on its thread count, and a law designed in each process (``lqr``'s Riccati equations) must
come out the same bits offline and in the nodes. One thread costs these small matrices
nothing (docs/performance.md).
"""

import os

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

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

"""A package's names imported on first use."""

import sys
import types

from gear_hil.base.lazy import lazy_exports
import pytest


def test_a_name_is_imported_on_first_use_and_kept(monkeypatch):
    package = types.ModuleType('lazy_pkg')
    monkeypatch.setitem(sys.modules, 'lazy_pkg', package)
    package.__getattr__, package.__dir__ = lazy_exports('lazy_pkg', {'sqrt': 'math'})
    import math

    assert 'sqrt' not in vars(package) and 'sqrt' in package.__dir__()
    assert package.sqrt is math.sqrt and vars(package)['sqrt'] is math.sqrt
    with pytest.raises(AttributeError, match="module 'lazy_pkg' has no attribute 'cos'"):
        package.cos

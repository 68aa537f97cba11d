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

"""Hypothesis strategies of valid parameter values, shared by the property-based tests.

Why a module and not a fixture: ``@given`` and ``@example`` take their strategies when a
test module is imported, before any fixture exists (a fixture could only hand a strategy
to a test drawing through ``st.data()``, which takes no ``@example``). Under
``--import-mode=importlib`` a test module cannot import a sibling test module or a
conftest.py, so this one lives in test/support/, which pytest.ini's ``pythonpath`` puts
on ``sys.path``: a plain module, imported as ``from param_strategies import leaf_value``.
It holds no tests and no fixtures (those belong in conftest.py files).
"""

from gear_hil.base.cpus import MAX_CPU
from hypothesis import strategies as st


def cpu_lists():
    """Return a strategy of Linux CPU lists: ``''`` (any CPU), ``'3'``, ``'0-2,5'``, ...

    Each part is a CPU or an ascending range ``a-b`` of CPUs 0 to MAX_CPU.
    """
    part = st.tuples(st.integers(0, MAX_CPU), st.integers(0, 8)).map(
        lambda p: str(p[0]) if p[1] == 0 else f'{p[0]}-{min(p[0] + p[1], MAX_CPU)}')
    return st.lists(part, max_size=3).map(','.join)


#: Text leaves with a format of their own (their ``check``), by leaf name: valid values
#: instead of free text, which the check would mostly reject.
TEXT_LEAVES = {'cpu_affinity': cpu_lists()}


def leaf_value(row):
    """Return a strategy of valid values for one described leaf (its type, range, choices).

    Parameters
    ----------
    row : dict
        One row of ``Params.describe()``: ``name``, ``type`` and, where the leaf has them,
        ``choices``, ``min``, ``max`` and ``min_exclusive``.
    """
    if row.get('choices'):
        return st.sampled_from(row['choices'])
    if row['type'] == 'bool':
        return st.booleans()
    if row['type'] == 'str':
        return TEXT_LEAVES.get(row['name'].rpartition('.')[2], st.text(max_size=10))
    lo, hi = row.get('min'), row.get('max')
    if row['type'] == 'int':
        return st.integers(0 if lo is None else int(lo), 2 ** 40 if hi is None else int(hi))
    return st.floats(-1e9 if lo is None else float(lo), 1e9 if hi is None else float(hi),
                     exclude_min=bool(row.get('min_exclusive')), allow_nan=False,
                     allow_infinity=False)

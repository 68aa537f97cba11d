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

# gear_hil: two commands on a fresh machine (Python 3.11, no ROS needed).
#   make demo   create .venv, install, run the main job: passive, the paper's PID and the
#               compensated-skyhook law, offline over seeds, then over DDS, then one report
#               of the passive recording against the PID's and the law's
#   make test   create .venv if missing, run every test
#   make check  the fast unit part (no DDS, no six-process stack, no whole-tree linters or
#               colcon build), under a minute

PYTHON ?= python3.11
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test check bench clean

$(STAMP): requirements.txt setup.py setup.cfg
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found; set PYTHON=..." >&2; exit 2; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

# Each demo writes new files under bags/ (recordings are never overwritten).
DEMO := bags/demo-$(shell date +%Y%m%d-%H%M%S)

# The law over DDS as offline: the plant publishes the airframe IMU it needs (contract v1.1).
LAW := --controller compensated-skyhook

demo: $(STAMP)
	$(VENV)/bin/gear-hil demo --seeds 10
	$(VENV)/bin/gear-hil demo --seeds 10 $(LAW)
	$(VENV)/bin/gear-hil run --grade D --speed 18 --mode passive --duration 10 --settle 2 --out $(DEMO)-passive.mcap
	$(VENV)/bin/gear-hil run --grade D --speed 18 --mode active --duration 10 --settle 2 --out $(DEMO)-pid.mcap
	$(VENV)/bin/gear-hil run --grade D --speed 18 --mode active --duration 10 --settle 2 $(LAW) --out $(DEMO)-law.mcap
	$(VENV)/bin/gear-hil report --passive $(DEMO)-passive.mcap --active $(DEMO)-pid.mcap $(DEMO)-law.mcap --settle 2 --out $(DEMO)-report

# Bytecode is cached (git ignores __pycache__): each of the hundreds of node processes the
# suite starts would otherwise compile the package again.
export PYTHONDONTWRITEBYTECODE :=

# Every test: all but the real-time ones on both cores (pytest-xdist; each worker has a ROS
# domain of its own, and lockstep runs do not depend on CPU time), then the real-time ones
# one at a time (they would share the cores with each other).
test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist worksteal -m 'not realtime' test
	$(PY) -m pytest -q -m realtime test

check: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist worksteal -m 'not ros and not slow and not lint' test

bench: $(STAMP)
	$(VENV)/bin/gear-hil bench

clean:
	rm -rf $(VENV) build install log *.egg-info

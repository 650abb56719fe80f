# make test | make demo | make bench | make bags — each sets up .venv first if it is missing.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# The development venvs install the exact versions of a lock file (hashes checked); `make lock`
# regenerates the locks from the requirements*.txt ranges with uv, itself pinned here.
LOCK := requirements-dev.lock
NUMPY1_LOCK := requirements-numpy1.lock
UV_VERSION := 0.13.15
TOOLS_VENV := .venv-tools
UV := $(TOOLS_VENV)/bin/uv
COMPILE := pip compile --generate-hashes --python-version 3.11 --upgrade --quiet \
	--custom-compile-command 'make lock'
# `make test-latest`: a throw-away venv of the newest versions the ranges allow.
LATEST_VENV := .venv-latest

# rclpy processes stay on loopback, on a domain of their own unless the caller picks one.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 61
export PYTHONUNBUFFERED := 1

NUMPY1_VENV ?= .venv-numpy1
NUMPY1_TESTS := test/core test/description test/lint/test_docs.py test/bag/test_bag_accel.py \
	test/bag/test_bag_check.py test/bag/test_bag_check_urdf.py test/bag/test_bag_stream.py \
	test/bag/test_bag_fleet.py

.PHONY: venv venv-numpy1 test test-numpy1 test-latest lock demo sim bench bags lint mutate docs generate figures clean

venv: $(STAMP)

# The last step compiles (or loads from numba's cache) every kernel and the joint-state callback,
# so that the first node started answers on the compiled path from its first message.
$(STAMP): $(LOCK) setup.py setup.cfg package.xml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --require-hashes -r $(LOCK)
	$(PY) -m pip install --no-deps --no-build-isolation -e .
	$(PY) -m invdyn_ros.node.native_build
	touch $@

$(UV):
	test -x $(TOOLS_VENV)/bin/python || python3 -m venv $(TOOLS_VENV)
	$(TOOLS_VENV)/bin/python -m pip install uv==$(UV_VERSION)

# Run after editing a requirements*.txt, or to take upstream releases (then make test).
lock: $(UV)
	$(UV) $(COMPILE) requirements-dev.txt -o $(LOCK)
	$(UV) $(COMPILE) requirements-numpy1.txt -o $(NUMPY1_LOCK)

# pytest's exit code 5 (no test collected) is a failure here, not a pass.
NO_TESTS_FAIL = rc=$$?; [ $$rc -ne 5 ] || { echo 'make test: no tests were collected'; rc=1; }; \
	exit $$rc
test: $(STAMP)
	$(PY) -m pytest -q test; $(NO_TESTS_FAIL)

# The core and invdyn_check on numpy 1.26 (what python3-numpy is on Jazzy), from a venv of its own.
$(NUMPY1_VENV)/.installed: $(NUMPY1_LOCK)
	test -x $(NUMPY1_VENV)/bin/python || python3 -m venv $(NUMPY1_VENV)
	$(NUMPY1_VENV)/bin/python -m pip install --require-hashes -r $(NUMPY1_LOCK)
	touch $@

venv-numpy1: $(NUMPY1_VENV)/.installed

# Its own numba cache: the other numba version would overwrite the main venv's kernels.
test-numpy1: $(NUMPY1_VENV)/.installed
	PYTHONPATH=$(CURDIR) NUMBA_CACHE_DIR=$(CURDIR)/$(NUMPY1_VENV)/numba-cache \
	$(NUMPY1_VENV)/bin/python -m pytest -q -p no:cacheprovider $(NUMPY1_TESTS)

# The whole suite on the newest releases within the ranges, in a venv made anew (with its own
# numba cache): finds the next upstream change before it reaches the lock. Not part of CI.
LATEST_PY := $(LATEST_VENV)/bin/python
LATEST_CACHE := NUMBA_CACHE_DIR=$(CURDIR)/$(LATEST_VENV)/numba-cache
test-latest:
	rm -rf $(LATEST_VENV)
	python3 -m venv $(LATEST_VENV)
	$(LATEST_PY) -m pip install --upgrade pip
	$(LATEST_PY) -m pip install --upgrade --upgrade-strategy eager -r requirements-dev.txt
	$(LATEST_PY) -m pip install --no-deps --no-build-isolation -e .
	$(LATEST_PY) -m pip list --format=freeze | grep -i -E '^(numpy|numba|mypy|ros-jazzy-rclpy)=='
	$(LATEST_CACHE) $(LATEST_PY) -m invdyn_ros.node.native_build
	$(LATEST_CACHE) $(LATEST_PY) -m pytest -q test; $(NO_TESTS_FAIL)

demo: $(STAMP)
	$(PY) -m tools.demo

# The closed loop on the bundled arm (invdyn_sim + invdyn_node, lock-step): the tracking table
# of PD alone, PD + gravity, PD + full feed-forward, and URDF vs identified parameters on a
# simulated arm with friction, armature and a payload; the plot goes to out/.
# config/invdyn.yaml and the manual's parameter tables, from the parameter declarations.
generate: $(STAMP)
	$(PY) -m invdyn_ros.cli.generate_docs

# The manual's figures, from the bundled bags and generated ones (FIGURES_ARGS=--sim: make sim's).
figures: $(STAMP)
	$(PY) -m tools.figures $(FIGURES_ARGS)

# The manual (doc/, Sphinx + MyST, the API reference by autodoc): any warning fails the build.
docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -q -b html doc out/docs
	@echo "make docs: out/docs/index.html ($$(ls out/docs/*.html | wc -l) pages)"

sim: $(STAMP)
	$(PY) -m invdyn_ros.sim.loop --plot out/sim_tracking.png

bench: $(STAMP)
	$(PY) bench/bench_core.py
	$(PY) bench/bench_node.py
	$(PY) bench/bench_memory.py
	$(PY) bench/bench_check.py
	$(PY) bench/bench_fleet.py
	$(PY) bench/bench_identify.py
	$(PY) bench/bench_sim.py

bags: $(STAMP)
	$(PY) -m tools.make_bags

# The ament linters (as tests), then mypy --strict on the rclpy-free layers (config: setup.cfg);
# both run, and either failing fails the target.
MYPY_PATHS := invdyn_ros/core invdyn_ros/description invdyn_ros/live invdyn_ros/errors.py
lint: $(STAMP)
	$(PY) -m pytest -q -p no:cacheprovider test/lint/test_flake8.py test/lint/test_pep257.py; \
	rc=$$?; $(PY) -m mypy --strict $(MYPY_PATHS) || rc=1; exit $$rc

# Source mutations one at a time (tools/mutate.py, on a temporary copy of the tree) against
# the core and description tests; fails unless every one is killed. Not part of `make test`.
mutate: $(STAMP)
	$(PY) -m tools.mutate

clean:
	rm -rf build install log .pytest_cache .mypy_cache $(LATEST_VENV)

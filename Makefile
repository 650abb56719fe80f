# make test | make demo | make bench | make bags — each sets up .venv first if it is missing.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# rclpy processes stay on loopback, on a domain of their own unless the caller picks one.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 61
export PYTHONUNBUFFERED := 1

NUMPY1_VENV ?= .venv-numpy1
NUMPY1_TESTS := test/core test/description test/lint/test_readme.py test/bag/test_bag_accel.py \
	test/bag/test_bag_check.py test/bag/test_bag_check_urdf.py test/bag/test_bag_stream.py \
	test/bag/test_bag_fleet.py

.PHONY: venv venv-numpy1 test test-numpy1 demo bench bags lint mutate clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt setup.py setup.cfg package.xml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -r requirements-dev.txt
	$(PY) -m pip install -e .
	touch $@

# pytest's exit code 5 (no test collected) is a failure here, not a pass.
test: $(STAMP)
	$(PY) -m pytest -q test; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo 'make test: no tests were collected'; exit 1; fi; exit $$rc

# The core and invdyn_check on numpy 1.26 (what python3-numpy is on Jazzy), from a venv of its own.
$(NUMPY1_VENV)/.installed: requirements-numpy1.txt
	test -x $(NUMPY1_VENV)/bin/python || python3 -m venv $(NUMPY1_VENV)
	$(NUMPY1_VENV)/bin/python -m pip install -r requirements-numpy1.txt
	touch $@

venv-numpy1: $(NUMPY1_VENV)/.installed

# Its own numba cache: the other numba version would overwrite the main venv's kernels.
test-numpy1: $(NUMPY1_VENV)/.installed
	PYTHONPATH=$(CURDIR) NUMBA_CACHE_DIR=$(CURDIR)/$(NUMPY1_VENV)/numba-cache \
	$(NUMPY1_VENV)/bin/python -m pytest -q -p no:cacheprovider $(NUMPY1_TESTS)

demo: $(STAMP)
	$(PY) -m tools.demo

bench: $(STAMP)
	$(PY) bench/bench_core.py
	$(PY) bench/bench_node.py
	$(PY) bench/bench_memory.py
	$(PY) bench/bench_check.py
	$(PY) bench/bench_fleet.py
	$(PY) bench/bench_identify.py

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
	rm -rf build install log .pytest_cache .mypy_cache

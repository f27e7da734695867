# syntrack: `make demo` reproduces the paper's scenarios, `make test` runs the suite.
# Both create the virtual environment (VENV, default .venv, Python 3.11+) when it is missing.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test test-core bench lint docs docs-check docs-check-fast embedded clean

$(STAMP): pyproject.toml requirements.lock
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' \
	  || { echo "syntrack needs Python 3.11 or newer (PYTHON=$(PYTHON))"; exit 1; }
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c requirements.lock -e '.[dev,mujoco,video,cluster,docs,ros,optimal]'
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/syntrack run paper-square --force --out runs/paper-square
	$(VENV)/bin/syntrack run paper-eight --force --out runs/paper-eight
	$(VENV)/bin/syntrack animate runs/paper-eight --to 20 --speed 2 --force
	@echo "figures and metrics in runs/paper-square and runs/paper-eight"

# Every extra is installed here, so a skipped test fails the run (tests/conftest.py). The C
# library's own tests (c/, golden vectors) run first: they need make and a C compiler. The ROS 2
# tests (tests/needs_ros/) run each in a network sandbox (scripts/ros_sandbox): they need root,
# unshare and ip.
test: $(STAMP)
	$(MAKE) -C c test
	SYNTRACK_FORBID_SKIPS=1 $(PY) -m pytest -q

# The suite on `pip install -e '.[dev]'` alone, in its own environment: only the MuJoCo, video,
# cluster, ROS and optimal-control tests (tests/needs_mujoco/, tests/needs_video/,
# tests/needs_cluster/, tests/needs_ros/, tests/needs_optimal/) may skip, each with its reason.
CORE_VENV ?= .venv-core
test-core:
	@test -x $(CORE_VENV)/bin/python || $(PYTHON) -m venv $(CORE_VENV)
	$(CORE_VENV)/bin/python -m pip install --quiet --disable-pip-version-check -c requirements.lock -e '.[dev]'
	SYNTRACK_SKIPS_ONLY_UNDER=tests/needs_mujoco/,tests/needs_video/,tests/needs_cluster/,tests/needs_ros/,tests/needs_optimal/ $(CORE_VENV)/bin/python -m pytest -q -rs -p no:cacheprovider

bench: $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -c requirements.lock -e '.[dev,mujoco,bench]'
	$(PY) bench/run.py
	$(PY) bench/identify.py   # two 60 s logs identified (exits 1 above 5 s)
	$(PY) bench/paths.py --check   # a 200-point path parameterised (exits 1 above 1 s)
	$(PY) bench/ros_lockstep.py   # the ROS 2 lockstep rate (root: a network namespace)

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests bench scripts

# The documentation site (mkdocs.yml) into site/: every warning is an error (--strict). The
# controllers, the scenario schema and each command's --help are generated from the code as it
# builds (scripts/docs_pages.py, the site's hook).
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

# Re-run the commands behind every table of numbers in README.md and docs/ and compare
# (scripts/docs_check.py), and check README.md's length and its links into docs/; -fast leaves
# out the slow tables (the MuJoCo runs).
DOCS := README.md docs/*.md docs/commands/*.md
docs-check: $(STAMP)
	$(PY) scripts/docs_check.py $(DOCS)

docs-check-fast: $(STAMP)
	$(PY) scripts/docs_check.py --fast $(DOCS)

# The C library on its embedded targets (docs/deploy.md): the Cortex-M4F size and stack report
# and the float golden-vector test on 32-bit ARM Linux under qemu-arm. Needs Debian's
# gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-user gcc-arm-linux-gnueabihf
# libc6-dev-armhf-cross (.ci/run installs them when missing).
embedded:
	$(MAKE) -C c cortex-m4f qemu-arm

clean:
	rm -rf runs site .pytest_cache c/build

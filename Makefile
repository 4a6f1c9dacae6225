# One entry point for every check: `make test` runs what CI runs (.ci/run calls it).
# `make demo` plans the built-in scenario. Both install what they need first: a venv in
# .venv with the pinned tools of requirements-dev.txt, rustfmt/clippy, and the extension
# built by maturin into the venv. Stamp files keep the install quick when nothing changed.

SHELL := /bin/bash
PYTHON ?= python3
CARGO ?= cargo
VENV := .venv
BIN := $(VENV)/bin
STAMPS := $(VENV)/.stamps
DEMO_DIR ?= skyroute-demo

RUST_SOURCES := Cargo.toml Cargo.lock $(shell find crates -name '*.rs' -o -name Cargo.toml 2>/dev/null)
# The scenarios live once, in python/skyroute/scenarios/ (so that the wheel ships them:
# maturin packs python/ and does not follow a symlinked folder); scenarios/ at the root is
# a symlink to it, the path the Rust tests, the docs and the examples use.

# The lowest Python that pyproject.toml declares (requires-python), which make test runs
# pytest on as well: python3.10 on PATH, or pyenv's newest 3.10 when pyenv has one.
PY_MIN_VERSION := 3.10
PY_MIN ?= $(shell python$(PY_MIN_VERSION) -c 'import sys; print(sys.executable)' 2>/dev/null || \
	PYENV_VERSION=$$(pyenv versions --bare 2>/dev/null | grep -E '^$(subst .,\.,$(PY_MIN_VERSION))\.[0-9]+$$' | tail -1) \
	python$(PY_MIN_VERSION) -c 'import sys; print(sys.executable)' 2>/dev/null)
VENV_MIN := .venv310
WHEELS := target/wheels

.PHONY: all install demo test lint fmt rust-lint rust-test py-lint py-test py-test-min bench fuzz \
	install-browser clean-stamps notices wheel sdist wheel-check docs

all: test

install: $(STAMPS)/develop $(STAMPS)/rust-components

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMPS)/deps: requirements-dev.txt requirements-docs.txt | $(BIN)/python
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt
	@mkdir -p $(STAMPS) && touch $@

$(STAMPS)/rust-components:
	@$(CARGO) fmt --version >/dev/null 2>&1 || rustup component add rustfmt
	@$(CARGO) clippy --version >/dev/null 2>&1 || rustup component add clippy
	@mkdir -p $(STAMPS) && touch $@

# The extension, built in release mode and installed (editable) into the venv.
$(STAMPS)/develop: $(STAMPS)/deps $(RUST_SOURCES) pyproject.toml
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(BIN)):$$PATH $(BIN)/maturin develop --release --quiet
	@mkdir -p $(STAMPS) && touch $@

demo: install
	$(BIN)/skyroute demo --out-dir $(DEMO_DIR)

test: install rust-lint rust-test py-lint py-test py-test-min docs

lint: install rust-lint py-lint

rust-lint: $(STAMPS)/rust-components
	$(PYTHON) tools/import_graph.py
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc -p skyroute-core --no-deps --quiet

rust-test:
	$(CARGO) test --workspace

py-lint: $(STAMPS)/deps
	$(BIN)/ruff check python tests tools build_backend docs/_ext
	$(BIN)/ruff format --check python tests tools build_backend docs/_ext
	$(BIN)/mypy

py-test: $(STAMPS)/develop
	MPLBACKEND=Agg $(BIN)/pytest

# The same pytest suite on the lowest declared Python, with the same abi3 extension (the
# one `maturin develop` built into python/skyroute/, which loads on 3.10 and later): a
# second venv whose site-packages points at python/, with requirements-min.txt.
$(VENV_MIN)/bin/python:
	@test -n "$(PY_MIN)" || { echo "make test needs Python $(PY_MIN_VERSION) (the lowest declared): install python$(PY_MIN_VERSION), or set PY_MIN=/path/to/python$(PY_MIN_VERSION)" >&2; exit 1; }
	$(PY_MIN) -m venv $(VENV_MIN)

$(VENV_MIN)/.stamps/deps: requirements-min.txt | $(VENV_MIN)/bin/python
	$(VENV_MIN)/bin/python -m pip install --quiet --disable-pip-version-check -r requirements-min.txt
	$(VENV_MIN)/bin/python -c 'import pathlib, sysconfig; pathlib.Path(sysconfig.get_paths()["purelib"], "skyroute-dev.pth").write_text("$(abspath python)\n")'
	@mkdir -p $(@D) && touch $@

# The browser tests (the viewer's JavaScript in Chromium) are left to the main run.
py-test-min: $(STAMPS)/develop $(VENV_MIN)/.stamps/deps
	MPLBACKEND=Agg $(VENV_MIN)/bin/python -m pytest -q -p no:cacheprovider --ignore=tests/browser

# The documentation site (mkdocs.yml) into site/: the API reference from the docstrings,
# the planner and map pages, and docs/tutorial.md, whose code runs during the build.
# Warnings are errors; it builds offline in seconds, so make test runs it.
docs: $(STAMPS)/develop
	MPLBACKEND=Agg $(BIN)/mkdocs build --strict --quiet

# THIRD_PARTY_NOTICES.md from the linked crates, the viewer's bundle and data/ (after a
# dependency or a viewer change; tests/test_notices.py fails when it is out of date).
notices: $(STAMPS)/deps
	$(BIN)/python tools/notices.py

# A manylinux2014 wheel (glibc 2.17, zig as the linker) and an sdist, into target/wheels.
$(STAMPS)/wheel-deps: requirements-wheel.txt $(STAMPS)/deps
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements-wheel.txt
	@mkdir -p $(STAMPS) && touch $@

wheel: $(STAMPS)/wheel-deps
	PATH=$(abspath $(BIN)):$$PATH $(BIN)/maturin build --release --zig --compatibility manylinux2014 --out $(WHEELS)

sdist: $(STAMPS)/deps
	$(BIN)/maturin sdist --out $(WHEELS)

# What the release CI runs on Linux: build the wheel, auditwheel, install it into a fresh
# venv, run the demo (tests/test_wheel.py). Minutes on two cores, so not in make test.
wheel-check: wheel
	$(BIN)/auditwheel show $$(ls -t $(WHEELS)/skyroute-*manylinux*.whl | head -1)
	SKYROUTE_WHEEL_TEST=1 MPLBACKEND=Agg $(BIN)/pytest -q tests/test_wheel.py

fmt: $(STAMPS)/deps $(STAMPS)/rust-components
	$(CARGO) fmt --all
	$(BIN)/ruff format python tests tools

bench: install
	$(CARGO) bench --workspace
	$(BIN)/python -m skyroute.bench.astar_bench

# Outside `make test`: the seeded fuzz driver (tools/fuzz) over the scenario loader,
# load_movingai, skyroute.astar and POST /api/plan, FUZZ_TIME seconds per class in worker
# subprocesses (aborts, panics and hangs are counted; report in bench-out/fuzz.json), then
# the full server load run (10,000 requests) and the long hypothesis profile. Fails when
# any of the three found a bad outcome.
FUZZ_TIME ?= 300
FUZZ_JOBS ?= 2
FUZZ_SEED ?= 16
fuzz: install
	@mkdir -p bench-out; status=0; \
	$(BIN)/python -m tools.fuzz --time $(FUZZ_TIME) --jobs $(FUZZ_JOBS) --seed $(FUZZ_SEED) \
		--json bench-out/fuzz.json || status=1; \
	SKYROUTE_LOAD_REQUESTS=10000 MPLBACKEND=Agg $(BIN)/pytest -q -s tests/test_server_load.py \
		-k under_load || status=1; \
	SKYROUTE_HYPOTHESIS_PROFILE=long MPLBACKEND=Agg $(BIN)/pytest -q tests/test_properties.py \
		|| status=1; \
	exit $$status

# The viewer's browser tests (tests/browser) need Debian's chromium and the Python packages
# of tests/browser/requirements.txt; without them they skip, except under CI=true, where
# .ci/run calls this first.
install-browser: $(STAMPS)/browser-deps
	@command -v chromium >/dev/null 2>&1 || (apt-get update && apt-get install -y chromium)

$(STAMPS)/browser-deps: tests/browser/requirements.txt $(STAMPS)/deps
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r tests/browser/requirements.txt
	@mkdir -p $(STAMPS) && touch $@

clean-stamps:
	rm -rf $(STAMPS) $(VENV_MIN)/.stamps

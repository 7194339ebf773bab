# Two commands a fresh machine needs: `make demo` and `make test`.
# Everything they need (a venv, maturin, numpy, ...) they install themselves.

CARGO ?= cargo
PYTHON ?= python3

# The Python side: a private venv with the dev dependency group of pyproject.toml,
# into which the release wheel is built and installed.
VENV ?= .venv
VENV_PYTHON := $(VENV)/bin/python
WHEEL_DIR ?= dist
PY_TESTS := crates/py/tests

DEMO_OUT ?= demo-output

DOCS_OUT ?= docs/_build/html

.PHONY: demo demo-rust test rust-test py-test py-venv py-wheel lint doc bench docs docs-html docs-test chromium

# The main demo, from nothing: venv (dev group, with matplotlib), wheel, run.
demo: py-wheel
	$(VENV_PYTHON) -m diffdrive demo --out $(DEMO_OUT)

# The Rust-only demo (motor, PWM, battery, tracking figures), no Python needed.
demo-rust:
	$(CARGO) run --release --example demo

test: lint rust-test py-test

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings
	$(CARGO) clippy -p diffdrive-py --all-targets --no-deps -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps

rust-test:
	$(CARGO) test --all-targets
	$(CARGO) test --doc

# The stamp is rebuilt when pyproject.toml (which lists the dev group) changes.
$(VENV)/.dev-installed: pyproject.toml
	test -x $(VENV_PYTHON) || $(PYTHON) -m venv $(VENV)
	$(VENV_PYTHON) -m pip install --quiet --upgrade "pip>=25.1"
	$(VENV_PYTHON) -m pip install --quiet --group dev
	touch $@

py-venv: $(VENV)/.dev-installed

py-wheel: py-venv
	rm -rf $(WHEEL_DIR)
	$(VENV)/bin/maturin build --release --interpreter $(VENV_PYTHON) --out $(WHEEL_DIR)
	$(VENV_PYTHON) -m pip install --quiet --force-reinstall --no-deps $(WHEEL_DIR)/diffdrive-*.whl

py-test: py-wheel
	$(VENV_PYTHON) -m pytest $(PY_TESTS)
	$(VENV_PYTHON) -m mypy crates/py/python/diffdrive $(PY_TESTS)/typing_usage.py
	$(VENV_PYTHON) -m mypy.stubtest diffdrive._diffdrive
	# Smoke run of the Python benchmark: it fails only if the implementations disagree.
	$(VENV_PYTHON) benches/python/bench_rollout.py --quick --only diffdrive,numpy

# Criterion (Rust) and the side-by-side Python table (diffdrive vs NumPy, JAX, Numba).
bench: py-wheel
	$(CARGO) bench
	$(VENV_PYTHON) -m pip install --quiet jax numba || echo "jax/numba not installed: the Python benchmark skips them"
	$(VENV_PYTHON) benches/python/bench_rollout.py

# The docs site: Sphinx over docs/ (guide pages run their code and draw their figures
# against the installed wheel; warnings fail the build), the rustdoc of both crates
# copied under it as rustdoc/, then the headless-Chromium check of the result.
$(VENV)/.docs-installed: pyproject.toml $(VENV)/.dev-installed
	$(VENV_PYTHON) -m pip install --quiet --group docs
	touch $@

docs: py-wheel docs-html docs-test

docs-html: $(VENV)/.docs-installed
	rm -rf $(DOCS_OUT)
	MPLBACKEND=Agg $(VENV)/bin/sphinx-build -b html -W --keep-going -n -q docs $(DOCS_OUT)
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps -p diffdrive -p diffdrive-core
	cp -r target/doc $(DOCS_OUT)/rustdoc

docs-test: chromium
	DOCS_HTML=$(DOCS_OUT) $(VENV_PYTHON) -m pytest -q -p no:cacheprovider docs/tests

# Chromium from the system's packages, when it is not there yet.
chromium:
	command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
		{ apt-get update && apt-get install -y chromium; }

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

.PHONY: demo demo-rust test rust-test py-test py-venv py-wheel lint doc bench miri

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

# Miri with Tree Borrows on the rollout's lane (SIMD block) and scalar paths at small
# sizes (tests/miri.rs, and the fast-path unit test that runs every instruction set
# the machine has: under Miri only the baseline). Not part of `make test`: it takes
# minutes. Needs the nightly toolchain; the components are added here. Isolation
# errors become warnings: the output-size check reads /proc/meminfo, which under
# Miri then fails cleanly (no limit known) instead of aborting the run.
MIRIFLAGS ?= -Zmiri-tree-borrows -Zmiri-isolation-error=warn
miri:
	rustup component add --toolchain nightly rust-src miri
	MIRIFLAGS="$(MIRIFLAGS)" $(CARGO) +nightly miri test -p diffdrive --test lib miri::
	MIRIFLAGS="$(MIRIFLAGS)" $(CARGO) +nightly miri test -p diffdrive-core --lib rollout::fast::tests

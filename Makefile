# Two commands a fresh machine needs: `make demo` and `make test`.
# Everything they need (a venv, maturin, numpy, ...) they install themselves.

CARGO ?= cargo
PYTHON ?= python3

# The Python side: a private venv with the dev dependency group of pyproject.toml,
# into which the wheel is built and installed.
VENV ?= .venv
VENV_PYTHON := $(VENV)/bin/python
WHEEL_DIR ?= dist
# Cargo's target directory for the wheel's build (see `test`).
WHEEL_TARGET ?= target/wheel
# The Cargo profile of that wheel: `local-wheel` (release optimisation, 16 codegen
# units, about half the build time; see Cargo.toml) for the demo, the tests and the
# docs; `make bench` builds with `release`, as the distribution wheel is.
WHEEL_PROFILE ?= local-wheel
# The RUSTFLAGS of that build. `-C target-cpu=native` compiles the kernels once, for
# this machine's instruction set, instead of once per set (baseline, AVX2,
# AVX-512), and `--cfg diffdrive_no_avx512` leaves out the AVX-512 kernels, which a
# CPU without them cannot run: 4.6 instead of 7.8 minutes on 2 cores. Such a wheel
# runs on the machine that built it, which is where make demo, test and docs use
# it. The run-time choice between the sets is the Rust tests' to check (every level
# the CPU has, bit for bit). `make bench` and `make wheel` build without these, as
# the distribution wheel is.
WHEEL_RUSTFLAGS ?= -C target-cpu=native --cfg diffdrive_no_avx512
PY_TESTS := crates/py/tests

DEMO_OUT ?= demo-output

# `make wheel`: the wheel for distribution, linked by zig against glibc 2.17 so it
# installs on any manylinux2014 system, not only on one as new as the build host.
MANYLINUX ?= manylinux2014
WHEELHOUSE ?= wheelhouse
# `make sdist-check`: where the sdist is built, unpacked, built again and tested.
SDIST_CHECK_DIR ?= target/sdist-check
DOCS_OUT ?= docs/_build/html

.PHONY: demo demo-rust test rust-checks rust-test rust-test-optimised py-test py-check py-venv py-wheel lint doc bench \
	py-pytest py-static package-check wheel sdist-check docs docs-html docs-test chromium miri

# The main demo, from nothing: venv (dev group, with matplotlib), wheel, run.
demo: py-wheel
	$(VENV_PYTHON) -m diffdrive demo --out $(DEMO_OUT)

# The Rust-only demo (motor, PWM, battery, tracking figures), no Python needed.
demo-rust:
	$(CARGO) run --release --example demo

# package-check adds about 15 s once the Rust tests have built the dependencies.
# sdist-check (a second build and a second full pytest run, several minutes) and
# wheel (zig rebuilds every crate) are separate targets; test_packaging.py checks
# in seconds that the sdist holds what its tests read.
#
# The optimised build of the extension is the longest job; it runs
# beside lint and the Rust tests in a target directory of its own, so the two cargo
# invocations never wait on each other's lock. Their cargo lines start with `+` so
# that make hands them its job server: all of cargo shares the 2 jobs of `-j2`. The
# Python tests start once both are done; pytest (one core) then runs beside the
# type checks, the benchmark smoke run and package-check.
test:
	$(MAKE) -j2 --output-sync=target rust-checks py-wheel
	$(MAKE) -j2 --output-sync=target py-check package-check

rust-checks:
	$(MAKE) lint
	$(MAKE) rust-test

lint:
	$(CARGO) fmt --all -- --check
	+$(CARGO) clippy --workspace --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps

rust-test:
	+$(CARGO) test --all-targets
	+$(CARGO) test --doc

# tests/lib optimised as a Rust user's `cargo build --release` compiles the kernels
# (Cargo's default 16 codegen units: the local-wheel profile). An LLVM miscompilation
# of the lane engine showed only in such a build; make test's Python tests run
# against a wheel built that way. Not part of `make test`: beside the wheel's build
# it added 9 minutes to a 13-minute CI run on 2 cores.
rust-test-optimised:
	$(CARGO) test --profile local-wheel --test lib

# The stamp is rebuilt when pyproject.toml (which lists the dev group) changes.
$(VENV)/.dev-installed: pyproject.toml
	test -x $(VENV_PYTHON) || $(PYTHON) -m venv $(VENV)
	$(VENV_PYTHON) -m pip install --quiet --upgrade "pip>=25.1"
	$(VENV_PYTHON) -m pip install --quiet --group dev
	touch $@

py-venv: $(VENV)/.dev-installed

py-wheel: py-venv
	rm -rf $(WHEEL_DIR)
	+RUSTFLAGS="$(WHEEL_RUSTFLAGS)" $(VENV)/bin/maturin build --profile $(WHEEL_PROFILE) --interpreter $(VENV_PYTHON) \
		--out $(WHEEL_DIR) --target-dir $(WHEEL_TARGET)
	$(VENV_PYTHON) -m pip install --quiet --force-reinstall --no-deps $(WHEEL_DIR)/diffdrive-*.whl

py-test: py-wheel
	$(MAKE) py-check

# The Python tests, type checks and benchmark smoke run against the installed wheel
# (the tests and the rest are independent: `make -j2` runs them side by side).
py-check: py-pytest py-static

py-pytest:
	$(VENV_PYTHON) -m pytest $(PY_TESTS)

py-static:
	$(VENV_PYTHON) -m mypy crates/py/python/diffdrive $(PY_TESTS)/typing_usage.py
	$(VENV_PYTHON) -m mypy.stubtest diffdrive._diffdrive
	# Smoke run of the Python benchmark: it fails only if the implementations disagree.
	$(VENV_PYTHON) benches/python/bench_rollout.py --quick --only diffdrive,numpy

# Both published crates as crates.io would receive them, without publishing: packed
# in one `cargo package` call, each is built from its .crate, and diffdrive's
# dependency on diffdrive-core resolves to the one just packed (cargo's temporary
# local registry), not to crates.io where it is not yet. The lists are what each
# crate ships. `--allow-dirty` lets a work in progress be checked too.
PUBLISHED_CRATES := -p diffdrive-core -p diffdrive
package-check:
	$(CARGO) package $(PUBLISHED_CRATES) --allow-dirty --list
	$(CARGO) package $(PUBLISHED_CRATES) --allow-dirty

# The distribution wheel: maturin links with zig (from PyPI, in the venv) for
# $(MANYLINUX), then auditwheel (from PyPI) must find the wheel consistent with
# manylinux_2_17; then the test suite runs against it. Not part of `make test`: zig
# builds every crate again (minutes), and the suite takes as long again.
wheel: py-venv
	$(VENV_PYTHON) -m pip install --quiet --group release
	rm -rf $(WHEELHOUSE)
	PATH="$(abspath $(VENV))/bin:$$PATH" $(VENV)/bin/maturin build --release --zig \
		--compatibility $(MANYLINUX) --interpreter $(VENV_PYTHON) --out $(WHEELHOUSE)
	$(VENV)/bin/auditwheel show $(WHEELHOUSE)/diffdrive-*.whl | tee $(WHEELHOUSE)/auditwheel.txt
	grep -q 'consistent with the following platform tag' $(WHEELHOUSE)/auditwheel.txt
	grep -q '"manylinux_2_17_x86_64"' $(WHEELHOUSE)/auditwheel.txt
	unzip -l $(WHEELHOUSE)/diffdrive-*.whl
	# It works where it is installed: a fresh venv, the wheel and numpy only.
	rm -rf $(WHEELHOUSE)/venv
	$(PYTHON) -m venv $(WHEELHOUSE)/venv
	$(WHEELHOUSE)/venv/bin/python -m pip install --quiet $(WHEELHOUSE)/diffdrive-*.whl
	$(WHEELHOUSE)/venv/bin/diffdrive --version
	$(WHEELHOUSE)/venv/bin/python -c "import diffdrive as dd; \
		w = dd.DcMotor.illustrative_soccer().step_response(voltage=5.0, time=0.045); \
		print(f'step response after 45 ms at 5 V: {w:.2f} rad/s')"
	# The test suite against this wheel (one codegen unit, every instruction set's
	# kernels: not the wheel make test builds), in a venv of its own with the dev group.
	rm -rf $(WHEELHOUSE)/test-venv
	$(PYTHON) -m venv $(WHEELHOUSE)/test-venv
	$(WHEELHOUSE)/test-venv/bin/python -m pip install --quiet --upgrade "pip>=25.1"
	$(WHEELHOUSE)/test-venv/bin/python -m pip install --quiet --group dev
	$(WHEELHOUSE)/test-venv/bin/python -m pip install --quiet --no-deps $(WHEELHOUSE)/diffdrive-*.whl
	$(WHEELHOUSE)/test-venv/bin/python -c \
		"import diffdrive, sys; assert '/site-packages/' in diffdrive.__file__, diffdrive.__file__"
	$(WHEELHOUSE)/test-venv/bin/python -m pytest -q -p no:cacheprovider $(PY_TESTS)

# What a user who installs from the sdist gets: build the sdist, build a wheel from
# it alone (pip, isolated build with maturin from PyPI), install that into a fresh
# venv with the test tools of the dev group, and run the test suite of the unpacked
# sdist against it. Compiled third-party crates are shared with the wheel's build in
# $(WHEEL_TARGET) (the sources compiled are the sdist's own).
sdist-check: py-venv
	rm -rf $(SDIST_CHECK_DIR)
	mkdir -p $(SDIST_CHECK_DIR)
	$(VENV)/bin/maturin sdist --out $(SDIST_CHECK_DIR)
	tar tzf $(SDIST_CHECK_DIR)/diffdrive-*.tar.gz
	tar xzf $(SDIST_CHECK_DIR)/diffdrive-*.tar.gz -C $(SDIST_CHECK_DIR)
	$(PYTHON) -m venv $(SDIST_CHECK_DIR)/venv
	$(SDIST_CHECK_DIR)/venv/bin/python -m pip install --quiet --upgrade "pip>=25.1"
	CARGO_TARGET_DIR="$(abspath $(WHEEL_TARGET))" $(SDIST_CHECK_DIR)/venv/bin/python -m pip wheel --quiet \
		--no-deps --wheel-dir $(SDIST_CHECK_DIR)/wheel $(SDIST_CHECK_DIR)/diffdrive-*.tar.gz
	cd $(SDIST_CHECK_DIR)/diffdrive-*/ && ../venv/bin/python -m pip install --quiet --group dev \
		../wheel/diffdrive-*.whl
	cd $(SDIST_CHECK_DIR)/diffdrive-*/ && ../venv/bin/python -c \
		"import diffdrive, sys; assert '/site-packages/' in diffdrive.__file__, diffdrive.__file__"
	cd $(SDIST_CHECK_DIR)/diffdrive-*/ && ../venv/bin/python -m pytest -q -p no:cacheprovider crates/py/tests

# Criterion (Rust) and the side-by-side Python table (diffdrive vs NumPy, JAX, Numba),
# against a wheel built with the release profile, as the distribution wheel is.
bench: WHEEL_PROFILE = release
bench: WHEEL_RUSTFLAGS =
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

# Miri with Tree Borrows on the rollout's lane (SIMD block) and scalar paths at small
# sizes (tests/miri.rs, and the engine unit test that runs every instruction set and lane width
# the machine has: under Miri only the baseline). Not part of `make test`: it takes
# minutes. Needs the nightly toolchain; the components are added here. Isolation
# errors become warnings: the output-size check reads /proc/meminfo, which under
# Miri then fails cleanly (no limit known) instead of aborting the run.
# -Zmiri-ignore-leaks: rayon's global pool keeps its worker threads for the life of
# the process, which Miri otherwise reports when the test binary's main thread ends.
MIRIFLAGS ?= -Zmiri-tree-borrows -Zmiri-isolation-error=warn -Zmiri-ignore-leaks
miri:
	rustup component add --toolchain nightly rust-src miri
	MIRIFLAGS="$(MIRIFLAGS)" $(CARGO) +nightly miri test -p diffdrive --test lib miri::
	# The output buffer's test maps large regions (huge pages through libc), which
	# Miri does not model; its unsafe code is the mmap wrapper, not the engine's.
	MIRIFLAGS="$(MIRIFLAGS)" $(CARGO) +nightly miri test -p diffdrive-core --lib rollout:: -- --skip buffers_are_zero

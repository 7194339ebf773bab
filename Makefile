# Two commands a fresh machine needs: `make demo` and `make test`.
# Everything they need (a venv, maturin, numpy, ...) they install themselves.

CARGO ?= cargo
PYTHON ?= python3

.PHONY: demo test rust-test lint doc bench

demo:
	$(CARGO) run --release --example demo

test: lint rust-test

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps

rust-test:
	$(CARGO) test --all-targets
	$(CARGO) test --doc

bench:
	$(CARGO) bench

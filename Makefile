# swarmsmc developer commands. `make test` is what CI runs (.ci/run).
PY ?= python3
VENV ?= .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test test-rust test-python lint bench bench-python fuzz fmt venv install clean

$(VPY):
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip

# Reinstall when the Rust or packaging sources change.
$(STAMP): $(VPY) pyproject.toml Cargo.toml $(shell find src -name '*.rs')
	$(VPY) -m pip install -q -e ".[test,dev]"
	touch $(STAMP)

venv: $(STAMP)
install: $(STAMP)

test: test-rust test-python

test-rust:
	cargo test --all-targets

test-python: $(STAMP)
	$(VPY) -m pytest -q tests/python

lint: $(STAMP)
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings
	$(VENV)/bin/ruff check python tests benches
	$(VENV)/bin/ruff format --check python tests benches

fmt: $(STAMP)
	cargo fmt
	$(VENV)/bin/ruff format python tests benches
	$(VENV)/bin/ruff check --fix python tests benches

bench:
	cargo bench

# Property-based geometry laws with many more cases than CI runs (bounded: ~1-2 min).
fuzz:
	PROPTEST_CASES=20000 cargo test --release --test geometry_props

bench-python: $(STAMP)
	$(VPY) benches/compare.py

clean:
	rm -rf $(VENV) target

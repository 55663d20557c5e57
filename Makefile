# swarmsmc developer commands. `make test` is what CI runs (.ci/run).
PY ?= python3
VENV ?= .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test test-rust test-python lint bench bench-python fuzz fmt venv install clean docs wheel wheel-check rl-check

$(VPY):
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip

# Reinstall when the Rust or packaging sources change.
$(STAMP): $(VPY) pyproject.toml Cargo.toml $(shell find src -name '*.rs')
	rm -f python/swarmsmc/_core.cpython-*.so  # a pre-abi3 build would shadow _core.abi3.so
	$(VPY) -m pip install -q -e ".[test,dev,docs]"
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

# Stable-Baselines3 PPO on a swarm task for 4 minutes, against the scripted baselines:
# the learning curve into target/ppo_swarm.png (and .json). Needs the [rl] extra
# (stable-baselines3, torch); not part of `make test`.
rl-check: $(STAMP)
	@$(VPY) -c "import stable_baselines3, torch" 2>/dev/null || { echo "rl-check: needs the [rl] extra: $(VPY) -m pip install stable-baselines3 torch"; exit 1; }
	$(VPY) -m pytest -q tests/python/test_envs_rl.py -p no:cacheprovider
	$(VPY) examples/ppo_swarm.py --minutes 4 --out target/ppo_swarm.png

bench-python: $(STAMP)
	$(VPY) benches/compare.py

# The docs site (mkdocs + material + mkdocstrings) into target/site; warnings are errors.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

# One abi3 wheel (cp311-abi3: every CPython >= 3.11) into target/wheels.
wheel: $(VPY)
	$(VPY) -m pip install -q "maturin>=1.9,<2"
	rm -f target/wheels/swarmsmc-*.whl
	$(VENV)/bin/maturin build --release --strip --out target/wheels
	@ls -l target/wheels/swarmsmc-*.whl

# Audits that wheel for symbols outside the 3.11 limited API (abi3audit), installs it in
# a fresh venv and flies a scenario with it.
wheel-check: wheel
	$(VPY) -m pip install -q "abi3audit>=0.0.20"
	$(VENV)/bin/abi3audit --strict --summary target/wheels/swarmsmc-*-cp311-abi3-*.whl
	rm -rf target/wheel-venv
	$(PY) -m venv target/wheel-venv
	target/wheel-venv/bin/pip install -q target/wheels/swarmsmc-*-cp311-abi3-*.whl
	cd target && wheel-venv/bin/python -c "import swarmsmc as sw; r = sw.simulate('tracking'); \
	    print(sw._core.__file__); print(r.summary()); print(r.to_html('wheel-check.html'))"

clean:
	rm -rf $(VENV) target

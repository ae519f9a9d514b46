# lamina — make help lists the targets.
VENV    ?= .venv
PY      := $(VENV)/bin/python
PIP     := $(PY) -m pip
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: help venv build wheel demo test test-rust test-py bench fmt lint typecheck clean

help: ## this list
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/' | expand -t 12

$(VENV)/.deps: pyproject.toml
	python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q "maturin>=1.5,<2"
	@# MuJoCo 4 splits the monolithic 3.x package: installed over a 3.x it is left broken
	@if $(PY) -c "import mujoco, sys; sys.exit(not mujoco.__version__.startswith('3.'))" 2>/dev/null; then \
	    $(PIP) uninstall -q -y mujoco; fi
	touch $@

venv: $(VENV)/.deps ## create .venv with the build and test tools

build: venv ## build the Rust core and install lamina into .venv, with the extras all, test and cluster
	PIP_QUIET=1 $(VENV)/bin/maturin develop --release -q --extras all,test,cluster

wheel: venv ## build lamina's wheel into dist/ (abi3: one wheel for CPython 3.10 and later)
	$(VENV)/bin/maturin build --release -q -o dist

demo: build ## simulate the built-in tabletop and write the results to lamina-demo/
	$(VENV)/bin/lamina demo --out lamina-demo

test: build ## cargo test + pytest (on every core, then the real-time tests alone)
	cargo test -p lamina --release -q
	$(PY) -m pytest -q -n auto -m "not realtime"
	$(PY) -m pytest -q -m realtime

bench: build ## install the peers (Open3D, scipy) and run the benchmarks
	@ldconfig -p | grep -q libusb-1.0 || { [ "$$(id -u)" = 0 ] && (apt-get install -y -q libusb-1.0-0 >/dev/null 2>&1 || (apt-get update -q >/dev/null && apt-get install -y -q libusb-1.0-0 >/dev/null)); } || echo "note: Open3D needs libusb-1.0 (apt-get install libusb-1.0-0)"
	@command -v pcl_voxel_grid >/dev/null || { [ "$$(id -u)" = 0 ] && (apt-get install -y -q pcl-tools >/dev/null 2>&1 || (apt-get update -q >/dev/null && apt-get install -y -q pcl-tools >/dev/null)); } || echo "note: bench_pcl.py needs PCL's tools (apt-get install pcl-tools)"
	PIP_QUIET=1 $(VENV)/bin/maturin develop --release -q --features bench --extras all,test,cluster,bench   # kiddo (the Rust peer), Open3D, scipy
	cargo bench -q -p lamina --bench kernels   # the kernels' criterion timings (target/criterion)
	$(PY) bench/run_all.py   # ends by writing docs/benchmarks.md's tables from bench/out (bench/tables.py)
	PIP_QUIET=1 $(VENV)/bin/maturin develop --release -q --extras all,test,cluster   # back to the plain build

fmt: ## format Rust code
	cargo fmt --all

lint: venv typecheck ## rustfmt --check, clippy, ruff and mypy (the [lint] extra)
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
	$(PIP) install -q "ruff>=0.17.7,<0.18"
	$(VENV)/bin/ruff check python tests bench

typecheck: venv ## mypy over the Python package
	$(PIP) install -q "mypy>=1.10" "tomli>=2"
	$(PY) -m mypy python/lamina

clean: ## remove build products
	cargo clean
	rm -rf $(VENV) lamina-demo

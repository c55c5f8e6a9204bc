# Affine Bake: set-up, demo, tests, benchmarks. Every target bootstraps .venv/ on first use.
PYTHON_311 ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
CORE_VENV := .venv-core
CORE_STAMP := $(CORE_VENV)/.installed
OPENEXR := 3.5.3
WHEEL_PLATFORMS := manylinux_2_28_x86_64 win_amd64 macosx_11_0_arm64
PIP := $(PY) -m pip --disable-pip-version-check -q

.PHONY: demo test test-core bench bench-quick lint wheels extension venv clean

demo: $(STAMP)
	$(PY) -m affine_bake demo --out demo_out

# The bpy tests in .venv, the rest in .venv-core (no bpy): each test runs once.
test: $(STAMP) wheels test-core
	$(PY) -m ruff check .
	$(PY) -m pytest -m bpy tests

# The pure core without bpy: proves the core needs no Blender.
test-core: $(CORE_STAMP)
	$(CORE_VENV)/bin/python -m pytest -m "not bpy" tests

bench: $(STAMP)
	$(PY) bench/run.py

bench-quick: $(STAMP)
	$(PY) bench/run.py --quick

lint: $(STAMP)
	$(PY) -m ruff check .

venv: $(STAMP)

$(STAMP): pyproject.toml
	@command -v $(PYTHON_311) >/dev/null 2>&1 || { \
	  echo "error: Python 3.11 is required (bpy 5.0.1 is built for it); install python3.11 or run make PYTHON_311=/path/to/python3.11" >&2; exit 1; }
	@$(PYTHON_311) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || { \
	  echo "error: $(PYTHON_311) is not Python 3.11" >&2; exit 1; }
	test -x $(PY) || $(PYTHON_311) -m venv $(VENV)
	$(PIP) install "bpy==5.0.1" "numpy<2" "OpenEXR==$(OPENEXR)" pytest hypothesis ruff matplotlib pyinstrument
	$(PIP) install --no-deps -e .
	touch $(STAMP)

$(CORE_STAMP): pyproject.toml
	test -x $(CORE_VENV)/bin/python || $(PYTHON_311) -m venv $(CORE_VENV)
	$(CORE_VENV)/bin/python -m pip --disable-pip-version-check -q install "numpy<2" \
	  "OpenEXR==$(OPENEXR)" pillow pytest hypothesis
	$(CORE_VENV)/bin/python -m pip --disable-pip-version-check -q install --no-deps -e .
	touch $(CORE_STAMP)

# The OpenEXR wheels the extension bundles (Blender ships numpy, not OpenEXR).
wheels: $(STAMP)
	@mkdir -p wheels
	@for p in $(WHEEL_PLATFORMS); do \
	  ls wheels/openexr-$(OPENEXR)-cp311-cp311-$$p.whl >/dev/null 2>&1 || \
	  $(PIP) download "OpenEXR==$(OPENEXR)" --only-binary=:all: --no-deps --platform $$p \
	    --python-version 3.11 --implementation cp --abi cp311 -d wheels || exit 1; \
	done

extension: wheels
	$(PY) -m affine_bake build-extension --out dist

clean:
	rm -rf $(VENV) $(CORE_VENV) wheels dist build demo_out .pytest_cache .ruff_cache

# Affine Bake: set-up, demo, tests, benchmarks. Every target bootstraps .venv/ on first use.
# bpy 5.1+ is built for Python 3.13 only; pyenv installs are found when python3.13 is not on PATH.
PYTHON_313 ?= $(shell for p in $$(command -v python3.13) $(HOME)/.pyenv/versions/3.13*/bin/python3.13 \
  /root/.pyenv/versions/3.13*/bin/python3.13; do "$$p" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 13))' \
  2>/dev/null && { echo "$$p"; break; }; done)
BPY := 5.2.*
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
CORE_VENV := .venv-core
CORE_STAMP := $(CORE_VENV)/.installed
WEB := tests/web
WEB_STAMP := $(WEB)/node_modules/.installed
OPENEXR := 3.5.3
WHEEL_PLATFORMS := manylinux_2_28_x86_64 win_amd64 macosx_11_0_arm64 macosx_10_15_x86_64
WHEEL_PYTHONS := 311 313
PIP := $(PY) -m pip --disable-pip-version-check -q

.PHONY: demo test test-core test-matrix bench bench-quick lint wheels extension venv clean

demo: $(STAMP)
	$(PY) -m affine_bake demo --out demo_out

# The bpy tests in .venv, the rest in .venv-core (no bpy): each test runs once.
test: $(STAMP) wheels test-core $(WEB_STAMP)
	$(PY) -m ruff check .
	$(PY) -m pytest -m bpy tests

# The pure core without bpy: proves the core needs no Blender.
test-core: $(CORE_STAMP)
	$(CORE_VENV)/bin/python -m pytest -m "not bpy" tests

# bpy 4.5 LTS, 5.0 and 5.3, each in .venvs/<version>/, on the Blender-facing test groups.
test-matrix: wheels
	$(PY) matrix/run.py

bench: $(STAMP)
	$(PY) bench/run.py

bench-quick: $(STAMP)
	$(PY) bench/run.py --quick

lint: $(STAMP)
	$(PY) -m ruff check .

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -n "$(PYTHON_313)" || { \
	  echo "error: Python 3.13 is required (bpy 5.2 LTS is built for it); install Python 3.13 (e.g. pyenv install 3.13) or run make PYTHON_313=/path/to/python3.13" >&2; exit 1; }
	@$(PYTHON_313) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 13))' || { \
	  echo "error: $(PYTHON_313) is not Python 3.13" >&2; exit 1; }
	test -x $(PY) || $(PYTHON_313) -m venv $(VENV)
	$(PIP) install "bpy==$(BPY)" "numpy>=2" "OpenEXR==$(OPENEXR)" pytest hypothesis ruff matplotlib pyinstrument distributed
	$(PIP) install --no-deps -e .
	touch $(STAMP)

# The glTF tests' tools: the Khronos validator, three.js and playwright-core from the npm
# registry (versions locked in tests/web/package-lock.json), Debian's chromium to drive.
$(WEB_STAMP): $(WEB)/package.json $(WEB)/package-lock.json
	@command -v node >/dev/null || { echo "error: Node.js (node, npm) is required for the glTF tests" >&2; exit 1; }
	command -v chromium >/dev/null || { apt-get install -y -q chromium || { apt-get update -q && apt-get install -y -q chromium; }; } \
	  || { echo "error: install Debian's chromium (apt-get install chromium) for the glTF tests" >&2; exit 1; }
	cd $(WEB) && npm ci --no-audit --no-fund --loglevel=error
	touch $(WEB_STAMP)

$(CORE_STAMP): pyproject.toml
	@test -n "$(PYTHON_313)" || { echo "error: Python 3.13 is required for $(CORE_VENV)" >&2; exit 1; }
	test -x $(CORE_VENV)/bin/python || $(PYTHON_313) -m venv $(CORE_VENV)
	$(CORE_VENV)/bin/python -m pip --disable-pip-version-check -q install "numpy>=2" \
	  "OpenEXR==$(OPENEXR)" pillow pytest hypothesis distributed
	$(CORE_VENV)/bin/python -m pip --disable-pip-version-check -q install --no-deps -e .
	touch $(CORE_STAMP)

# The OpenEXR wheels the extension bundles (Blender ships numpy, not OpenEXR).
wheels: $(STAMP)
	@mkdir -p wheels
	@for v in $(WHEEL_PYTHONS); do for p in $(WHEEL_PLATFORMS); do \
	  ls wheels/openexr-$(OPENEXR)-cp$$v-cp$$v-$$p.whl >/dev/null 2>&1 || \
	  $(PIP) download "OpenEXR==$(OPENEXR)" --only-binary=:all: --no-deps --platform $$p \
	    --python-version 3.$${v#3} --implementation cp --abi cp$$v -d wheels || exit 1; \
	done; done

extension: wheels
	$(PY) -m affine_bake build-extension --out dist

clean:
	rm -rf $(VENV) .venvs $(CORE_VENV) wheels dist build demo_out .pytest_cache .ruff_cache

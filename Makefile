# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-$(shell cksum requirements.txt | cut -d' ' -f1)
# The same suite on the oldest supported Blender (4.5 LTS), in its own environment.
LTS_VENV  := .venv-lts
LTS_STAMP := $(LTS_VENV)/.installed-$(shell cksum requirements-lts.txt | cut -d' ' -f1)

.PHONY: venv demo test test-lts bench lint format package clean

$(STAMP): requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	rm -f $(VENV)/.installed-* && touch $@

$(LTS_STAMP): requirements-lts.txt
	$(PYTHON) -m venv $(LTS_VENV)
	$(LTS_VENV)/bin/python -m pip install --quiet --disable-pip-version-check -r requirements-lts.txt
	rm -f $(LTS_VENV)/.installed-* && touch $@

venv: $(STAMP)

demo: $(STAMP)  ## render the built-in demo scene to out/demo.{png,exr,blend}
	$(PY) tools/render_demo.py --output out

test: $(STAMP)  ## the whole suite, on bpy 5.0
	$(PY) -m pytest tests

test-lts: $(LTS_STAMP)  ## the whole suite, on bpy 4.5 LTS
	$(LTS_VENV)/bin/python -m pytest tests -p no:cacheprovider

BENCH_STAMP := $(VENV)/.bench-$(shell cksum requirements-bench.txt | cut -d' ' -f1)

$(BENCH_STAMP): requirements-bench.txt $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-bench.txt
	rm -f $(VENV)/.bench-* && touch $@

bench: $(STAMP) $(BENCH_STAMP)  ## speed, scale, bake, light transport, cameras, image quality, viewport: bench/results.json
	$(PY) bench/speed.py
	$(PY) bench/scale.py
	$(PY) bench/bake.py
	$(PY) bench/light_transport.py
	$(PY) bench/cameras.py
	$(PY) bench/image_quality.py
	$(PY) bench/run.py

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP)
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

package: $(STAMP)  ## the installable extension zip in dist/
	$(PY) tools/package.py --output dist

clean:
	rm -rf $(VENV) $(LTS_VENV) out dist test_failures

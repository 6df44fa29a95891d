# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-$(shell cksum requirements.txt | cut -d' ' -f1)
# The same suite on the oldest supported Blender (4.5 LTS), in its own environment.
LTS_VENV  := .venv-lts
LTS_STAMP := $(LTS_VENV)/.installed-$(shell cksum requirements-lts.txt | cut -d' ' -f1)

.PHONY: venv demo test test-lts test-vulkan bench lint format package clean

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

# The GPU tests again on Vulkan (Mesa's lavapipe where there is no GPU; the pip bpy module has
# no switch for it, tools/gpu_backend.py selects it): a subset that draws every kind of
# program (final renders with folded and read values, tiles, passes, adaptive samples; the
# viewport's; path tracing, depth of field, denoising; coverage; motion blur, also from the
# data texture; a group's; the bake probe; panoramas and stereo; a Blender material of every
# shader node, folded and read, and one read where it is shaded), and test_vulkan.py: the
# session is on Vulkan, and Vulkan's images are OpenGL's within 1/255. 2.5 minutes on 2 cores.
VULKAN_TESTS := tests/gpu/test_vulkan.py tests/gpu/test_render.py tests/gpu/test_passes.py \
	tests/gpu/test_acceleration.py tests/gpu/test_errors.py tests/gpu/test_viewport.py \
	tests/gpu/test_light_transport.py tests/gpu/test_coverage.py tests/gpu/test_bake.py \
	tests/gpu/test_cameras.py \
	tests/gpu/test_adaptive.py::test_adaptive_pixels_are_their_centre_sample_or_fully_sampled \
	tests/gpu/test_join_renders.py::test_a_block_read_from_the_data_texture_renders_the_same \
	tests/gpu/test_join_renders.py::test_grouped_bodies_render_as_the_same_bodies_inlined \
	tests/gpu/test_blender_materials.py::test_a_material_of_every_node_type_gives_numpys_colour_through_the_volume \
	tests/gpu/test_blender_materials.py::test_geometry_gives_the_rendered_normal_and_the_direction_to_the_camera
LDCONFIG := $(shell command -v ldconfig || echo /sbin/ldconfig)

test-vulkan: $(STAMP)  ## the GPU tests of every kind of program, on Vulkan (Mesa's lavapipe)
	@if ! $(LDCONFIG) -p | grep -q 'libvulkan\.so\.1' \
	    || ! ls /usr/share/vulkan/icd.d/lvp_icd.*.json >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "make test-vulkan: installing Mesa's Vulkan drivers (lavapipe)"; \
	    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
	      --no-install-recommends mesa-vulkan-drivers libvulkan1; \
	  else \
	    echo "make test-vulkan needs Vulkan with Mesa's lavapipe; as root:" \
	      "apt-get install mesa-vulkan-drivers libvulkan1"; \
	    exit 1; \
	  fi; \
	fi
	SPHERETRACER_GPU_BACKEND=vulkan $(PY) -m pytest $(VULKAN_TESTS) -p no:cacheprovider

BENCH_STAMP := $(VENV)/.bench-$(shell cksum requirements-bench.txt | cut -d' ' -f1)

$(BENCH_STAMP): requirements-bench.txt $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-bench.txt
	rm -f $(VENV)/.bench-* && touch $@

bench: $(STAMP) $(BENCH_STAMP)  ## speed, scale, conversion, bake, light transport, cameras, image quality, materials, viewport: bench/results.json
	$(PY) bench/speed.py
	$(PY) bench/scale.py
	$(PY) bench/convert.py
	$(PY) bench/bake.py
	$(PY) bench/light_transport.py
	$(PY) bench/cameras.py
	$(PY) bench/image_quality.py
	$(PY) bench/materials.py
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

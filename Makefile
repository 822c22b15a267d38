# The two commands of the quick start: `make demo` and `make test`.
# Each builds its own virtual environment in .venv with only Python.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-boundscheck test-reference gallery clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,plot,cluster,video]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/scanshade render scenes/teapot.toml -o teapot.png --stats
	@echo "wrote teapot.png"

test: $(STAMP)
	$(BIN)/python -m pytest -q

# The rasterizer, clipping and robustness (fuzz) tests again with bounds checks, in an
# empty kernel cache; tests/raster holds the probe that proves the checks are on.
test-boundscheck: $(STAMP)
	cache=$$(mktemp -d) && NUMBA_BOUNDSCHECK=1 NUMBA_CACHE_DIR=$$cache \
	  $(BIN)/python -m pytest -q tests/raster tests/robust $(wildcard tests/geometry/test_clip.py); \
	  status=$$?; rm -rf $$cache; exit $$status

clean:
	rm -rf $(VENV) teapot.png

# scanshade against OpenGL itself: Mesa through OSMesa, then through an EGL surfaceless context
# (the way where OSMesa is gone, Mesa >= 25.1); .ci/install-reference installs the system libraries.
test-reference: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[reference]'
	$(BIN)/python -m pytest -q -rs tests/reference
	SCANSHADE_GL_PLATFORM=egl $(BIN)/python -m pytest -q -rs tests/reference

# The README's gallery: every example scene in every mode.
gallery: $(STAMP)
	$(BIN)/python docs/gallery/make_gallery.py > docs/gallery/table.md
	$(BIN)/python -m scanshade render scenes/teapot.toml -o docs/gallery/teapot.png
	$(BIN)/python -m scanshade render scenes/models/sample.glb -o docs/gallery/gltf_sample.png

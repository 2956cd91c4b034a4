# The two quick-start commands (README): `make demo` and `make test`.
# Each creates the virtual environment, builds the C++ core and installs the package on its own,
# and is safe to run again (the build folder makes a second run an incremental rebuild).

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
SOURCES := $(shell find cpp src -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.py' \)) CMakeLists.txt pyproject.toml

.PHONY: demo test install install-test docs clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Build requirements are installed once into the venv so rebuilds need no isolated build env.
$(VENV)/.build-deps: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet "scikit-build-core>=0.10" "nanobind>=2.4" "cmeel-eigen>=3.4.0"
	touch $@

# `SLAMLENS_NATIVE=1 make install` builds for this machine's CPU (-march=native, CMake option SLAMLENS_NATIVE);
# the value is always passed so that a cached ON never outlives a plain `make install` (touch a source to rebuild).
NATIVE_FLAG := -Ccmake.define.SLAMLENS_NATIVE=$(if $(SLAMLENS_NATIVE),ON,OFF)

$(VENV)/.installed: $(VENV)/.build-deps $(SOURCES)
	$(BIN)/python -m pip install --quiet --no-build-isolation $(NATIVE_FLAG) ".[test]"
	touch $@

install: $(VENV)/.installed

demo: install
	$(BIN)/slamlens demo

# The C++ unit tests (cpp/tests) use doctest's header (Debian doctest-dev), installed here only if missing;
# CMake builds them with the module when it finds the header. They run first, so pytest prints the last line.
DOCTEST_HEADER := /usr/include/doctest/doctest.h
CPP_TESTS = ls build/*/slamlens_cpp_tests 2>/dev/null | head -1

$(DOCTEST_HEADER):
	apt-get install -y -q doctest-dev || (apt-get update -q && apt-get install -y -q doctest-dev)

# The HTML report's test opens the page in headless Chromium (Debian chromium: ~125 MB download, ~410 MB on disk,
# half a minute), installed here only if missing, without the recommended extras.
CHROMIUM := /usr/bin/chromium

$(CHROMIUM):
	apt-get install -y -q --no-install-recommends chromium || \
		(apt-get update -q && apt-get install -y -q --no-install-recommends chromium)

test: $(DOCTEST_HEADER) $(CHROMIUM) install
	@test -n "$$($(CPP_TESTS))" || { rm -f $(VENV)/.installed; $(MAKE) install; }
	"$$($(CPP_TESTS))"
	$(BIN)/python -m pytest -q

# An API reference generated from the docstrings (pdoc, from PyPI) into docs/api/; not part of the quick start.
docs: install
	$(BIN)/python -m pip install --quiet "pdoc>=14"
	$(BIN)/pdoc --docformat restructuredtext --output-directory docs/api slamlens

clean:
	rm -rf build $(VENV) docs/api

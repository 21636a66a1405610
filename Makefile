# granfluct: every step of the workflow goes through this Makefile.
#   make setup   venv from PyPI (pinned), the LAMMPS plugin, the granfluct command
#   make reproduce   every figure and number of the paper, and an HTML report
#                (PRESET=quick, the default, <= 30 min on 2 cores; PRESET=paper)
#   make demo    short homogeneous-gas study: figures and summary in results/demo
#   make test    fast test suite (real LAMMPS on small systems; pytest -m "not slow")
#   make test-all   make test, then the slow tier (long LAMMPS runs, the kill matrix of
#                interrupted runs; pytest -m slow): what .ci/run runs
#   make typecheck   mypy, strict on the typed results, records and report
#   make bench   benchmarks (bench/), results in bench/results
#   make section3 / make section2   the long physics validations (results/)
PYTHON  ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
BUILD   := build
PLUGIN  := $(BUILD)/granfluctplugin.so
STAMP   := $(VENV)/.granfluct-installed
# the wheel's package directory (lmp, liblammps.so.0, include/lammps); found without importing it
LMPDIR   = $(shell $(PY) -c 'import importlib.util as u, os; print(os.path.dirname(u.find_spec("lammps").origin))')
GRANFLUCT_VERSION := $(shell sed -n 's/^version *= *"\(.*\)"/\1/p' pyproject.toml)
# portable default (-march=native or x86-64-v3 measured within the 5-10 % noise of the
# development VM for fix dsmc, and they break on older nodes of a cluster)
CXXFLAGS ?= -O3
PLUGIN_SRC := $(wildcard src_fix/*.cpp)
PLUGIN_HDR := $(wildcard src_fix/*.h)
export LD_LIBRARY_PATH := $(abspath $(VENV)/lib):$(LD_LIBRARY_PATH)
export LAMMPS_PLUGIN_PATH := $(abspath $(BUILD))
export OMP_NUM_THREADS ?= 1

.PHONY: typecheck setup plugin reproduce demo test test-all test-cpp bench kick-study homogeneous-methods section3 section2 clean distclean

setup: $(STAMP) $(PLUGIN)

$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --disable-pip-version-check -r requirements.lock
	$(VENV)/bin/pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

plugin: $(PLUGIN)

# The wheel's LAMMPSConfig.cmake is not relocatable: build by hand against its
# headers and liblammps.so.0 (see DEVELOPERS.md).  -ffile-prefix-map: the source paths
# that error messages embed (FLERR) are relative to the tree, not to this checkout; the
# MPICH wrapper's compiler is called without the wrapper, whose rpath would name the venv
# (libmpi is the one lmp has loaded): the binary, and so the run keys, are the same in
# every checkout of the same sources.  PLUGIN_CXX=... overrides that compiler.
$(PLUGIN): $(PLUGIN_SRC) $(PLUGIN_HDR) $(STAMP)
	@mkdir -p $(BUILD)
	$(eval LMPDIR_ := $(LMPDIR))
	$(eval LMPVER := $(shell LD_LIBRARY_PATH=$(abspath $(VENV)/lib) $(LMPDIR_)/lmp -h | sed -n 's/.*Simulator - \([0-9]* [A-Za-z]* [0-9]*\).*/\1/p'))
	@test -n "$(LMPVER)" || { echo "cannot read the LAMMPS version from $(LMPDIR_)/lmp -h"; exit 1; }
	$(eval MPICXX_ := $(or $(PLUGIN_CXX),$(firstword $(shell $(VENV)/bin/mpicxx -show))))
	@test -n "$(MPICXX_)" || { echo "cannot read the compiler of $(VENV)/bin/mpicxx -show (set PLUGIN_CXX)"; exit 1; }
	$(MPICXX_) -std=c++17 $(CXXFLAGS) -fno-math-errno -fPIC -shared -DLAMMPS_SMALLBIG \
	  -ffile-prefix-map=$(CURDIR)=. \
	  -DGRANFLUCT_LAMMPS_VERSION='"$(LMPVER)"' -DGRANFLUCT_VERSION='"$(GRANFLUCT_VERSION)"' \
	  -I$(LMPDIR_)/include/lammps -I$(VENV)/include -Isrc_fix \
	  $(PLUGIN_SRC) -o $@.tmp $(LMPDIR_)/liblammps.so.0 -L$(VENV)/lib -lmpi -Wl,-rpath,'$$ORIGIN'
	mv $@.tmp $@

test-cpp: $(BUILD)/test_random $(BUILD)/test_exact_sum $(BUILD)/test_format \
          $(BUILD)/test_dsmc_parts $(BUILD)/test_strip_sums $(BUILD)/test_edmd_parts
	$(BUILD)/test_random
	$(BUILD)/test_exact_sum
	$(BUILD)/test_format
	$(BUILD)/test_dsmc_parts
	$(BUILD)/test_strip_sums
	$(BUILD)/test_edmd_parts

$(BUILD)/test_random: tests/cpp/test_random.cpp src_fix/granfluct_random.h
	@mkdir -p $(BUILD)
	g++ -std=c++17 -O2 -Isrc_fix $< -o $@

$(BUILD)/test_format: tests/cpp/test_format.cpp src_fix/granfluct_format.h src_fix/granfluct_random.h
	@mkdir -p $(BUILD)
	g++ -std=c++17 -O2 -Isrc_fix $< -o $@

# fix dsmc's parts without LAMMPS (src_fix/dsmc_*.h): -O3 -fno-math-errno as the plugin
$(BUILD)/test_dsmc_parts: tests/cpp/test_dsmc_parts.cpp tests/cpp/checks.h \
                          $(wildcard src_fix/dsmc_*.h) \
                          src_fix/granfluct_moments.h src_fix/granfluct_random.h
	@mkdir -p $(BUILD)
	g++ -std=c++17 -O3 -fno-math-errno -Isrc_fix $< -o $@

# fix edmd's engine without LAMMPS (src_fix/edmd_*), -O3 -fno-math-errno as the plugin
$(BUILD)/test_edmd_parts: tests/cpp/test_edmd_parts.cpp tests/cpp/checks.h src_fix/edmd_engine.cpp \
                          $(wildcard src_fix/edmd_*.h) src_fix/granfluct_random.h \
                          src_fix/granfluct_wall_laws.h
	@mkdir -p $(BUILD)
	g++ -std=c++17 -O3 -fno-math-errno -Isrc_fix $< src_fix/edmd_engine.cpp -o $@

# compute strip/sums' kernel (exact sums: <mpi.h>), -O3 -fno-math-errno as the plugin
$(BUILD)/test_strip_sums: tests/cpp/test_strip_sums.cpp src_fix/strip_sums.h src_fix/granfluct_exact_sum.h src_fix/granfluct_random.h $(STAMP)
	@mkdir -p $(BUILD)
	$(VENV)/bin/mpicxx -std=c++17 -O3 -fno-math-errno -Isrc_fix $< -o $@

# the exact sums include <mpi.h>: the venv's compiler wrapper
$(BUILD)/test_exact_sum: tests/cpp/test_exact_sum.cpp src_fix/granfluct_exact_sum.h src_fix/granfluct_random.h $(STAMP)
	@mkdir -p $(BUILD)
	$(VENV)/bin/mpicxx -std=c++17 -O2 -Isrc_fix $< -o $@

# the tiers are chosen by the marker slow (pyproject.toml), not by file name
test: setup test-cpp
	$(VENV)/bin/pytest -q -m "not slow" tests

test-all: test typecheck
	$(VENV)/bin/pytest -q -m slow tests

PRESET ?= quick
reproduce: setup
	$(VENV)/bin/granfluct reproduce --preset $(PRESET) --out results/$(notdir $(basename $(PRESET)))

demo: setup
	$(VENV)/bin/granfluct demo --out results/demo

# the typed model from summary to report (pyproject's [tool.mypy]: strict)
typecheck: setup
	$(VENV)/bin/mypy

bench: setup
	$(PY) -m bench.run_benchmarks --out bench/results
	$(PY) -m bench.bench_wall --out bench/results
	$(PY) -m bench.bench_dsmc_instructions --out bench/results
	$(PY) -m bench.bench_dsmc_vibrated --out bench/results
	$(PY) -m bench.bench_edmd --out bench/results
	$(PY) -m bench.bench_vibrated_methods --out bench/results

# the white-noise kick interval of the event-driven MD: sigma_E^2, a2 against tau_k beside
# DSMC (~15 min on one core; docs/validation/edmd.md)
kick-study: setup
	$(VENV)/bin/granfluct study kick-interval --out results/kick_interval

# the homogeneous gas by EDMD beside DSMC (docs/validation/edmd.md)
homogeneous-methods: setup
	$(VENV)/bin/granfluct study homogeneous-methods --out results/homogeneous_methods

# paper sec. III: sigma_E^2(alpha), pdfs, elastic limit (DSMC, ~11 min on 2 cores)
section3: setup
	$(VENV)/bin/granfluct study section3 --statistics full --out results/section3

# paper sec. II by DSMC: the Fig. profiles system, then the L and square size scans (~20 min)
section2: setup
	$(VENV)/bin/granfluct run dsmc-vibrated --N 1000 --H 200 --density 0.05 --alpha 0.99 \
	  --wall thermal --T0 1 --seed 1 --production 40000 --sample-every 0.5 \
	  --dump-every 20 --out results/vib_profiles_dsmc
	$(VENV)/bin/granfluct figures --runs results/vib_profiles_dsmc --out results/vib_profiles_dsmc/figures
	$(VENV)/bin/granfluct study section2-scan --scan L --out results/scan_L
	$(VENV)/bin/granfluct study section2-scan --scan square --out results/scan_square

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)

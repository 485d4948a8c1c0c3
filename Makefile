# selfcharge — the two commands of docs/contract.md.
#   make demo   install missing Debian packages, build, run the chain on sample_data/ -> out/demo/
#   make test   install missing Debian packages, build, run the whole ctest suite
BUILD ?= build
JOBS  ?= $(shell nproc)
export CCACHE_BASEDIR := $(CURDIR)

.PHONY: all deps configure build demo test test-asan test-sanitize fuzz bench python-venv clean

all: build

deps:
	bash scripts/setup-deps.sh

configure: deps
	cmake --preset release -B $(BUILD) >/dev/null

build: configure
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	bash scripts/demo.sh $(BUILD)/bin/selfcharge out/demo

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900

# ASan + UBSan build of everything and the whole suite (not part of CI: a cold
# sanitizer build takes ~20 min on 2 cores). LeakSanitizer is off because
# OpenCV/FFmpeg keep process-lifetime allocations.
test-asan: deps
	cmake --preset asan -B build-asan >/dev/null
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=0 ctest --output-on-failure -j $(JOBS) --timeout 1800 -E 'cli_'

# ASan + UBSan (-fno-sanitize-recover=all) over the unit tests of core, io,
# fit, imaging, dem, turing and compare, and the fuzz regression replay; not
# the CLI/Python tests (they need the whole application, which the subset does
# not build: hence also GTEST_FILTER='-DemCli.*' for the one gtest that runs
# the selfcharge binary). Run by .ci/run after
# `make test`. It builds 112 ninja steps (every library and 9 test
# executables under ASan). Cold build + run, measured from fresh clones on the
# 2-core machine: 21-24 min; the whole .ci/run 32 min (docs/fuzz.md).
SANITIZE_BUILD ?= build-sanitize
SANITIZE_TESTS := core_tests io_tests fit_tests imaging_tests imaging_analysis_tests turing_tests \
  dem_tests compare_tests fuzz_regression_tests
test-sanitize: deps
	cmake --preset asan -B $(SANITIZE_BUILD) >/dev/null
	cmake --build $(SANITIZE_BUILD) -j $(JOBS) --target $(SANITIZE_TESTS)
	cd $(SANITIZE_BUILD)/bin && export ASAN_OPTIONS=detect_leaks=0 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 GTEST_FILTER='-DemCli.*' && \
	  for t in $(SANITIZE_TESTS); do echo "test-sanitize: $$t"; ./$$t --gtest_brief=1 || exit 1; done

# libFuzzer targets (clang-14, ASan+UBSan) in build-fuzz/, each run for
# FUZZ_SECONDS (default 60) from fuzz/corpus/; findings in build-fuzz/fuzz-findings/.
FUZZ_SECONDS ?= 60
fuzz: deps
	cmake --preset fuzz >/dev/null
	cmake --build build-fuzz -j $(JOBS) --target fuzzers
	FUZZ_SECONDS=$(FUZZ_SECONDS) bash fuzz/run.sh build-fuzz

# The Python module (docs/python.md) into a venv that sees Debian's numpy,
# xarray and h5py; offline (no package index), built by setup.py's CMake.
VENV ?= .venv
python-venv: deps
	/usr/bin/python3 -m venv --system-site-packages $(VENV)
	$(VENV)/bin/pip install --no-build-isolation --no-index .

bench: build
	bash scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) out

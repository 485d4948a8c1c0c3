# selfcharge — the two commands of CONTRACT.md.
#   make demo   install missing Debian packages, build, run the chain on sample_data/ -> out/demo/
#   make test   install missing Debian packages, build, run the whole ctest suite
BUILD ?= build
JOBS  ?= $(shell nproc)
export CCACHE_BASEDIR := $(CURDIR)

.PHONY: all deps configure build demo test test-asan bench clean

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

bench: build
	bash scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) out

# vtb — top-level entry points. Each target installs what is missing, configures and builds.
#   make demo     run the default scenario into out/demo
#   make test     run every test (unit, integration, end-to-end on $VTB_DATA_DIR)
#   make bench    build and run the benchmarks
#   make asan     build and run the unit tests under AddressSanitizer + UBSan
#   make docs     regenerate docs/components.md from the component registry
# PRESET=debug (or release, asan-ubsan) picks the CMake preset; default release.

PRESET ?= release
BUILD  := build/$(PRESET)
VTB    := $(BUILD)/bin/vtb
DEMO_SCENARIO ?= scenarios/mars-traverse.yaml
CTEST_JOBS ?= 2

.PHONY: all deps configure build demo test bench asan docs clean

all: build

deps:
	@scripts/install-deps

configure: deps
	@cmake --preset $(PRESET) >/dev/null

build: configure
	@cmake --build --preset $(PRESET)

demo: build
	$(VTB) run $(DEMO_SCENARIO) --out out/demo
	@echo "demo: results in out/demo (summary.json)"

test: build
	ctest --preset $(PRESET) -j $(CTEST_JOBS)

bench: build
	@set -e; for b in $(BUILD)/bench/*_bench; do echo "== $$b"; $$b; done

asan:
	@$(MAKE) --no-print-directory test PRESET=asan-ubsan

docs: build
	$(VTB) components --markdown > docs/components.md

clean:
	rm -rf build out

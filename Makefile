# vtb — top-level entry points. Each target installs what is missing, configures and builds.
#   make demo     run the default scenario into out/demo
#   make test     run every test (unit, integration, end-to-end on $VTB_DATA_DIR)
#   make bench    build and run the benchmarks
#   make asan     build and run the unit tests under AddressSanitizer + UBSan
#   make fuzz     fuzz the MCAP readers, the scenario loader and the importers' line parsers for
#                 FUZZ_SECONDS each (default 60) under ASan/UBSan (clang)
#   make docs     regenerate docs/components.md from the component registry and docs/networks.md
#                 with the shipped scenarios' component networks (scripts/draw-networks)
# PRESET=debug (or release, asan-ubsan) picks the CMake preset; default release.

PRESET ?= release
BUILD  := build/$(PRESET)
VTB    := $(BUILD)/bin/vtb
DEMO_SCENARIO ?= scenarios/mars-traverse.yaml
CTEST_JOBS ?= 2

.PHONY: all deps configure build demo test bench asan fuzz docs clean
FUZZ_SECONDS ?= 60
FUZZ_BUILD := build/fuzz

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

fuzz: deps
	@cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DVTB_BUILD_FUZZ=ON -DVTB_BUILD_TESTS=OFF -DVTB_BUILD_BENCH=OFF -DVTB_WERROR=OFF \
	  "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" >/dev/null
	@cmake --build $(FUZZ_BUILD) --target mcap_reader_fuzz scenario_fuzz importer_lines_fuzz
	@mkdir -p $(FUZZ_BUILD)/corpus $(FUZZ_BUILD)/scenario_corpus $(FUZZ_BUILD)/corpus-importer-lines
	$(FUZZ_BUILD)/src/mcap/mcap_reader_fuzz -max_total_time=$(FUZZ_SECONDS) -max_len=65536 -print_final_stats=1 \
	  $(FUZZ_BUILD)/corpus src/mcap/fuzz/corpus
	@# The scenario loader (YAML text -> validated board; src/board/fuzz/scenario_fuzz.cpp).
	$(FUZZ_BUILD)/src/board/scenario_fuzz -max_total_time=$(FUZZ_SECONDS) -max_len=16384 -timeout=10 -print_final_stats=1 \
	  $(FUZZ_BUILD)/scenario_corpus src/board/fuzz/corpus
	@# The importers' line parsers (CARMEN, MRCLAM, Victoria Park; src/record/fuzz/importer_lines_fuzz.cpp).
	$(FUZZ_BUILD)/src/record/importer_lines_fuzz -max_total_time=$(FUZZ_SECONDS) -max_len=8192 -print_final_stats=1 \
	  $(FUZZ_BUILD)/corpus-importer-lines src/record/fuzz/corpus

docs: build
	$(VTB) components --markdown > docs/components.md
	scripts/draw-networks --vtb $(VTB)

clean:
	rm -rf build out

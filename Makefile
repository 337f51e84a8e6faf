# starcal: the two commands a newcomer needs.
#   make demo   install what is missing, build, simulate an OG-VT rotation series, calibrate it
#   make test   build and run the test suite
# and for CI / robustness work (docs/robustness.md):
#   make test-sanitize   the test suite built with ASan + UBSan in $(SAN_BUILD)
#   make test-sanitize-ci  the part of it CI runs (SAN_CI_TESTS)
#   make fuzz            libFuzzer targets (clang) built in $(FUZZ_BUILD), each run FUZZ_SECONDS
BUILD ?= build
JOBS ?= $(shell nproc)
DEMO_OUT ?= demo-out
SAN_BUILD ?= build-sanitize
# Extra ctest arguments of the sanitized run (e.g. SAN_CTEST_ARGS="-L fast" for a subset).
SAN_CTEST_ARGS ?=
# Optimisation of the sanitized build (-O1: ASan's reports stay exact, the tests run fast enough).
SAN_OPT ?= -O1 -DNDEBUG
# The sanitized subset CI runs (docs/robustness.md): the modules that parse input files and
# handle the stars (core, catalog, image, detect, camera, astrometry, identify). The whole
# sanitized suite costs ~43 CPU-minutes to compile, more than CI's 20 minutes on 2 cores.
SAN_CI_TESTS ?= test_core test_catalog test_image test_detect test_camera test_astrometry test_identify_lis
SAN_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
empty :=
space := $(empty) $(empty)
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 5
FUZZ_JOBS ?= $(JOBS)

.PHONY: all deps build demo test test-sanitize test-sanitize-ci fuzz bench clean

all: build

deps:
	./scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

demo: deps build
	./scripts/demo.sh $(BUILD)/tools/starcal $(DEMO_OUT)

test: deps build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# Sanitized suite: every UBSan finding is fatal, ASan reports leaks too.
$(SAN_BUILD)/CMakeCache.txt:
	cmake -S . -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=Release -DSTARCAL_SANITIZE=ON -DSTARCAL_BUILD_BENCH=OFF \
	  "-DCMAKE_CXX_FLAGS_RELEASE=$(SAN_OPT)"

test-sanitize: deps $(SAN_BUILD)/CMakeCache.txt
	cmake --build $(SAN_BUILD) -j$(JOBS)
	cd $(SAN_BUILD) && $(SAN_ENV) ctest --output-on-failure -j$(JOBS) $(SAN_CTEST_ARGS)

# CI's share of it: the executables of SAN_CI_TESTS only.
test-sanitize-ci: deps $(SAN_BUILD)/CMakeCache.txt
	cmake --build $(SAN_BUILD) -j$(JOBS) --target $(SAN_CI_TESTS)
	cd $(SAN_BUILD) && $(SAN_ENV) ctest --output-on-failure -j$(JOBS) -L '^($(subst $(space),|,$(SAN_CI_TESTS)))$$'

# libFuzzer targets (needs clang and libclang-rt-14-dev): build, then a short run of each.
fuzz:
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_BUILD_TYPE=Release -DSTARCAL_BUILD_FUZZ=ON -DSTARCAL_SANITIZE=ON -DSTARCAL_BUILD_BENCH=OFF \
	  "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined" \
	  "-DCMAKE_C_FLAGS=-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined"
	cmake --build $(FUZZ_BUILD) -j$(JOBS) --target fuzz_all fuzz_make_image_seeds
	$(FUZZ_BUILD)/fuzz/fuzz_make_image_seeds $(FUZZ_BUILD)/fuzz/generated-seeds
	./fuzz/run_fuzz.sh $(FUZZ_BUILD)/fuzz $(FUZZ_SECONDS) $(FUZZ_JOBS)

bench: deps build
	./scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(DEMO_OUT) $(SAN_BUILD) $(FUZZ_BUILD)

# starcal: the two commands a newcomer needs.
#   make demo   install what is missing, build, simulate an OG-VT rotation series, calibrate it
#   make test   build and run the test suite
# and for CI / robustness work (docs/robustness.md):
#   make test-sanitize   the test suite built with ASan + UBSan in $(SAN_BUILD)
#   make fuzz            libFuzzer targets (clang) built in $(FUZZ_BUILD), each run FUZZ_SECONDS
BUILD ?= build
JOBS ?= $(shell nproc)
DEMO_OUT ?= demo-out
SAN_BUILD ?= build-sanitize
# Extra ctest arguments of the sanitized run (e.g. SAN_CTEST_ARGS="-L fast" for a subset).
SAN_CTEST_ARGS ?=
# Optimisation of the sanitized build: -O1 compiles ~2x faster than -O2 and keeps ASan's reports exact.
SAN_OPT ?= -O1 -DNDEBUG
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 5
FUZZ_JOBS ?= $(JOBS)

.PHONY: all deps build demo test test-sanitize fuzz bench clean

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
test-sanitize: deps
	cmake -S . -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=Release -DSTARCAL_SANITIZE=ON -DSTARCAL_BUILD_BENCH=OFF \
	  "-DCMAKE_CXX_FLAGS_RELEASE=$(SAN_OPT)"
	cmake --build $(SAN_BUILD) -j$(JOBS)
	cd $(SAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
	  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ctest --output-on-failure -j$(JOBS) $(SAN_CTEST_ARGS)

# libFuzzer targets (needs clang and libclang-rt-14-dev): build, then a short run of each.
fuzz:
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_BUILD_TYPE=Release -DSTARCAL_BUILD_FUZZ=ON -DSTARCAL_SANITIZE=ON -DSTARCAL_BUILD_BENCH=OFF \
	  "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined" \
	  "-DCMAKE_C_FLAGS=-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined"
	cmake --build $(FUZZ_BUILD) -j$(JOBS) --target fuzz_all
	./fuzz/run_fuzz.sh $(FUZZ_BUILD)/fuzz $(FUZZ_SECONDS) $(FUZZ_JOBS)

bench: deps build
	./scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(DEMO_OUT) $(SAN_BUILD) $(FUZZ_BUILD)

# starcal: the two commands a newcomer needs.
#   make demo   install what is missing, build, simulate an OG-VT rotation series, calibrate it
#   make test   build and run the test suite
# and for CI / robustness work (docs/robustness.md):
#   make test-sanitize   the whole test suite built with clang, ASan + UBSan in $(SAN_BUILD), then
#                        a short run of every libFuzzer target of the same build (what CI runs)
#   make fuzz            the libFuzzer targets of $(SAN_BUILD), each run FUZZ_SECONDS
#   make test-aarch64    the flight modules cross-built for aarch64 in $(AARCH64_BUILD), their
#                        tests run under qemu-user (docs/packaging.md; what CI runs)
BUILD ?= build
JOBS ?= $(shell nproc)
DEMO_OUT ?= demo-out
# Unity batches (CMake UNITY_BUILD): the sources of a target compiled UNITY_BATCH at a time, so
# the heavy headers (Eigen, Ceres, nlohmann-json) are parsed and their templates compiled once
# per batch. Halves a build from scratch (docs/robustness.md); UNITY=OFF for one file per unit.
UNITY ?= ON
UNITY_BATCH ?= 16
UNITY_FLAGS = -DCMAKE_UNITY_BUILD=$(UNITY) -DCMAKE_UNITY_BUILD_BATCH_SIZE=$(UNITY_BATCH)
SAN_BUILD ?= build-sanitize
# The long runs left out of the sanitized suite (1 350 of its 1 950 CPU seconds in session 4, with
# them CI took 47 min; the last four 270 s of its ~700 in session 6): each repeats, on more frames
# or more noise draws or through the whole CLI, code that shorter sanitized tests run too
# (docs/robustness.md lists the sibling of each). `make test` runs them all.
SAN_LONG_TESTS = LisSimulated\.(SmallCameraStellarium|OgvtStellarium)$$|ImagesEndToEnd\.|ModelSelection\.FullSeries|FalseDetections\.PureNoiseFullFrame|CentroidAccuracy\..*/[23]$$|GaugeFixedPolynomial\.OrthogonalityByNumericalIntegration|PlanMonteCarlo\.|OpenCvExport\.(PolynomialField|BrownConrady)|Tetra3RealFrames\.ChosenModel|Resumption\.KilledRun|HotPixelMap\.RecoversStatic|report_browser_test|PlanDesign\.
# Extra ctest arguments of the sanitized run (SAN_CTEST_ARGS= for every test, or e.g.
# SAN_CTEST_ARGS="-L test_core" for a subset).
SAN_CTEST_ARGS ?= -E '$(SAN_LONG_TESTS)'
# Optimisation of the sanitized build (-O1: ASan's reports stay exact, the tests run fast enough).
SAN_OPT ?= -O1 -DNDEBUG
SAN_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# The sanitized build is also the fuzz build: every library carries libFuzzer's coverage
# instrumentation (-fsanitize=fuzzer-no-link), the fuzz targets link -fsanitize=fuzzer.
SAN_FLAGS = -fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined
FUZZ_SECONDS ?= 5
FUZZ_JOBS ?= $(JOBS)
# Seconds per fuzz target in the short run that ends `make test-sanitize`.
FUZZ_SMOKE_SECONDS ?= 5
# Writes the image seeds, then runs every fuzz target; append the seconds per target and the jobs.
FUZZ_RUN = $(SAN_BUILD)/fuzz/fuzz_make_image_seeds $(SAN_BUILD)/fuzz/generated-seeds && \
  ./fuzz/run_fuzz.sh $(SAN_BUILD)/fuzz

# The aarch64 cross build (flight modules only, cmake/aarch64-linux-gnu.cmake) and its ctest arguments.
AARCH64_BUILD ?= build-aarch64
AARCH64_CTEST_ARGS ?=

.PHONY: all deps deps-aarch64 build demo test test-sanitize test-aarch64 fuzz bench clean

all: build

deps:
	./scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(UNITY_FLAGS)

build: $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

demo: deps build
	./scripts/demo.sh $(BUILD)/tools/starcal $(DEMO_OUT)

test: deps build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# Sanitized suite (clang: its ASan + UBSan build of the whole tree costs a third of GCC's):
# every UBSan finding is fatal, ASan reports leaks too.
$(SAN_BUILD)/CMakeCache.txt:
	cmake -S . -B $(SAN_BUILD) -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_BUILD_TYPE=Release -DSTARCAL_SANITIZE=ON -DSTARCAL_BUILD_FUZZ=ON -DSTARCAL_BUILD_BENCH=OFF \
	  "-DSTARCAL_RELEASE_FLAGS=$(SAN_OPT)" $(UNITY_FLAGS) \
	  "-DCMAKE_CXX_FLAGS=$(SAN_FLAGS)" "-DCMAKE_C_FLAGS=$(SAN_FLAGS)"

test-sanitize: deps $(SAN_BUILD)/CMakeCache.txt
	cmake --build $(SAN_BUILD) -j$(JOBS)
	cd $(SAN_BUILD) && $(SAN_ENV) ctest --output-on-failure -j$(JOBS) $(SAN_CTEST_ARGS)
	$(FUZZ_RUN) $(FUZZ_SMOKE_SECONDS) $(FUZZ_JOBS)

# libFuzzer targets (the sanitized build's): build, write the image seeds, run each FUZZ_SECONDS.
fuzz: deps $(SAN_BUILD)/CMakeCache.txt
	cmake --build $(SAN_BUILD) -j$(JOBS) --target fuzz_all fuzz_make_image_seeds
	$(FUZZ_RUN) $(FUZZ_SECONDS) $(FUZZ_JOBS)

deps-aarch64:
	./scripts/install-deps.sh --aarch64

$(AARCH64_BUILD)/CMakeCache.txt:
	cmake -S . -B $(AARCH64_BUILD) -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake -DSTARCAL_FLIGHT_ONLY=ON \
	  -DCMAKE_BUILD_TYPE=Release $(UNITY_FLAGS)

# Flight modules for aarch64 (Debian's cross compiler, arm64 libraries by multiarch), their tests
# under qemu-aarch64 (the toolchain file's CMAKE_CROSSCOMPILING_EMULATOR).
test-aarch64: deps-aarch64 $(AARCH64_BUILD)/CMakeCache.txt
	cmake --build $(AARCH64_BUILD) -j$(JOBS)
	cd $(AARCH64_BUILD) && ctest --output-on-failure -j$(JOBS) $(AARCH64_CTEST_ARGS)

bench: deps build
	./scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(DEMO_OUT) $(SAN_BUILD) $(AARCH64_BUILD)

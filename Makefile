# Thin entry points; CMake does the work. Every target installs what it needs
# first (deploy/bootstrap.sh is idempotent).
BUILD_DIR ?= build
JOBS ?= 2
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=RelWithDebInfo

.PHONY: all bootstrap build test eval fuzz clang bench demo tsan clean

all: build

bootstrap:
	@./deploy/bootstrap.sh

build: bootstrap
	cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS)
	cmake --build $(BUILD_DIR) -j$(JOBS)

# The fast, still-real suite: unit + integration tests (real SQLite files, a
# real loopmapd on a loopback port). Slow real-data evaluations are `make eval`.
test: build
	cd $(BUILD_DIR) && ctest -LE eval --output-on-failure -j$(JOBS) --timeout 600

eval: build
	cd $(BUILD_DIR) && ctest -L eval --output-on-failure --timeout 3600

# The libFuzzer targets (tests/fuzz), built by clang in build-fuzz with every
# library instrumented, each run for T seconds from its seed corpus.
T ?= 60
fuzz: bootstrap
	cmake --preset fuzz
	cmake --build --preset fuzz
	./tests/fuzz/run_fuzzers.sh build-fuzz $(T)

# The whole tree built by clang (the fuzzers need it to keep compiling).
clang: bootstrap
	cmake --preset clang
	cmake --build --preset clang

bench: build
	./bench/run_all.sh $(BUILD_DIR)

demo: build
	./deploy/demo.sh $(BUILD_DIR)

# Server tests under ThreadSanitizer (Debian's libraries are not instrumented:
# deploy/tsan.supp silences their internals, never our code).
tsan: bootstrap
	cmake --preset tsan
	cmake --build build-tsan -j$(JOBS) --target map_session_test map_service_test
	TSAN_OPTIONS="halt_on_error=1 suppressions=$(CURDIR)/deploy/tsan.supp" ./build-tsan/bin/map_session_test
	TSAN_OPTIONS="halt_on_error=1 suppressions=$(CURDIR)/deploy/tsan.supp" ./build-tsan/bin/map_service_test

clean:
	rm -rf $(BUILD_DIR)

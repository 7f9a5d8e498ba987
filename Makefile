# Thin entry points; CMake does the work. Every target installs what it needs
# first (deploy/bootstrap.sh is idempotent).
BUILD_DIR ?= build
JOBS ?= 2
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=RelWithDebInfo

.PHONY: all bootstrap build test eval bench demo clean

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

bench: build
	./bench/run_all.sh $(BUILD_DIR)

demo: build
	./deploy/demo.sh $(BUILD_DIR)

clean:
	rm -rf $(BUILD_DIR)

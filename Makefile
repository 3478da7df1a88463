# glocal: two commands on a fresh Debian 12 machine.
#   make demo   installs what is missing, builds Release, runs the default mission
#   make test   installs what is missing, builds, runs every test (what CI runs)

BUILD ?= build
RELEASE_BUILD ?= build-release
JOBS ?= $(shell nproc)
DEMO_MISSION ?= config/missions/maze.yaml
DEMO_DRIFT ?= moderate
DEMO_SEED ?= 1
# Warnings are errors in CI.
WERROR ?= $(if $(CI),ON,OFF)
CMAKE_FLAGS ?=

.PHONY: all deps build test demo compose format clean

all: build

deps:
	docker/install_deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGLOCAL_WERROR=$(WERROR) $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j$(JOBS)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS)

demo: deps
	cmake -S . -B $(RELEASE_BUILD) -DCMAKE_BUILD_TYPE=Release -DGLOCAL_BUILD_TESTS=OFF $(CMAKE_FLAGS)
	cmake --build $(RELEASE_BUILD) -j$(JOBS)
	@echo "glocal demo: the paper's maze at $(DEMO_DRIFT) drift, explored autonomously (every component"
	@echo "a separate process, lockstep); the run ends when no reachable frontier is left, and the"
	@echo "evaluator scores coverage, collisions and drift against ground truth (run folder below)."
	$(RELEASE_BUILD)/apps/glocal run $(DEMO_MISSION) --drift $(DEMO_DRIFT) --seed $(DEMO_SEED)

# docker/compose.yaml is generated from the demo mission; a test checks it is up to date.
compose: build
	$(BUILD)/apps/glocal compose $(DEMO_MISSION) > docker/compose.yaml

format:
	git ls-files '*.cc' '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(RELEASE_BUILD)

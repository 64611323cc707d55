# Thin wrapper over CMake. On a fresh Debian 12 machine:
#   make demo     - installs what is missing, builds the CLI and plugins, runs the trash-disposal task end to end
#   make test     - installs what is missing, builds, checks formatting, runs the whole suite
#   make sanitize - the unit suite again under ASan+UBSan (the second step before sending a change)
BUILD   ?= build
SAN_BUILD ?= build-sanitize
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 20
JOBS    ?= $(shell nproc)
PREFIX  ?= /usr/local

# libopenblas0-pthread: OpenCV's ml module multiplies its matrices through the
# system BLAS; Debian's default (the reference BLAS) makes the study's
# networks and logistic regression 4-6x slower (docs/performance.md).
DEBIAN_PACKAGES := cmake g++ make pkg-config clang-format libopenblas0-pthread \
  libeigen3-dev libopencv-dev libopencv-contrib-dev libyaml-cpp-dev libfcl-dev \
  catch2 libvalijson-dev libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev \
  libcpp-httplib-dev libbenchmark-dev libzmq3-dev ccache

SOURCES = $(shell git ls-files '*.cpp' '*.hpp' 2>/dev/null)

# BehaviorTree.CPP 4 (not packaged by Debian) for the ilbert_btcpp adapter and
# its equivalence tests: `make test` builds its release tarball once into a
# local prefix outside the repository; without the tarball they are skipped.
BTCPP_TARBALL ?= ../shared/vendor/BehaviorTree.CPP-4.10.0.tar.gz
BTCPP_PREFIX  ?= $(or $(XDG_CACHE_HOME),$(HOME)/.cache)/ilbert/behaviortree_cpp-4.10.0

.PHONY: setup btcpp web-setup configure build demo test sanitize fuzz bench results install format format-check clean

setup:
	@missing=$$(for p in $(DEBIAN_PACKAGES); do \
	  dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing: $$missing"; \
	  SUDO=$$([ "$$(id -u)" -eq 0 ] || echo sudo); \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends $$missing; \
	fi

# The browser tests (tests/web): Debian's Chromium, Node.js and npm if
# missing, then Playwright from tests/web/package-lock.json.
web-setup:
	@missing=""; [ -x /usr/bin/chromium ] || missing="chromium"; \
	command -v npm >/dev/null 2>&1 || missing="$$missing nodejs npm"; \
	if [ -n "$$missing" ]; then \
	  echo "installing: $$missing"; \
	  SUDO=$$([ "$$(id -u)" -eq 0 ] || echo sudo); \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends $$missing; \
	fi
	@cd tests/web && if [ ! -f node_modules/playwright-core/package.json ] || \
	  [ package-lock.json -nt node_modules/.package-lock.json ]; then npm ci --no-audit --no-fund; fi

btcpp: setup
	@cmake/build_btcpp.sh "$(BTCPP_TARBALL)" "$(BTCPP_PREFIX)"

# ccache (installed by setup) keeps rebuilds of a fresh clone short; paths
# under the checkout are hashed relative to it, so two clones share hits.
export CCACHE_BASEDIR := $(CURDIR)
LAUNCHER = $(if $(shell command -v ccache 2>/dev/null),-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

configure: setup
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$(BTCPP_PREFIX)" $(LAUNCHER)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

# The demo needs the CLI and the plugins (ilbert_runtime), none of the tests.
demo: configure
	cmake --build $(BUILD) -j$(JOBS) --target ilbert_runtime
	$(BUILD)/bin/ilbert run pipelines/trash_disposal.yaml --out out/demo --force

test: btcpp build format-check web-setup
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# The unit suite built with ASan and UBSan at -O1 in its own folder; any
# finding fails it (docs/reliability.md). Its own step after `test` (CI runs
# both, .ci/run): a second build and the unit suite at -O1. The hidden RGB-D
# end-to-end run (rendering and tracking some 1200 frames, no parser the rest
# of the suite does not reach) stays in the plain build. OpenBLAS (OpenCV's
# LAPACK) starts no thread pool: likely what once crashed LeakSanitizer's
# exit-time scan (exit 86, no leak; docs/reliability.md). Only BLAS
# threading differs; the classifiers run one BLAS thread anyway.
SAN_TESTS ?= ~[rgbd_run]
sanitize: setup
	cmake -S . -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
	  -DILBERT_SANITIZE=ON -DILBERT_BUILD_BENCH=OFF $(LAUNCHER)
	cmake --build $(SAN_BUILD) -j$(JOBS)
	cd $(SAN_BUILD) && OPENBLAS_NUM_THREADS=1 ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:exitcode=86 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 bin/ilbert_unit_tests "$(SAN_TESTS)" --order rand --rng-seed 1

fuzz:
	@$(MAKE) --no-print-directory setup DEBIAN_PACKAGES="$(DEBIAN_PACKAGES) clang libclang-rt-14-dev"
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g" -DILBERT_FUZZ=ON -DILBERT_BUILD_TESTS=OFF -DILBERT_BUILD_BENCH=OFF
	cmake --build $(FUZZ_BUILD) -j$(JOBS) --target fuzz_yaml fuzz_pipeline fuzz_world fuzz_recording fuzz_bt_xml
	tests/fuzz/run.sh $(abspath $(FUZZ_BUILD)) $(FUZZ_SECONDS)

bench: build
	$(BUILD)/bin/ilbert_bench --benchmark_counters_tabular=true

# docs/results.md and docs/results/*.svg: the paper's study (§4.3) on 20
# simulated participants, written by `ilbert eval study` (docs/study.md).
# All eight classifiers of Tables 1 and 2 by default; STUDY_MODELS=a,b picks
# some. Table 2 extends the cohort by the study block's `extended:` groups
# (trash: the paper's 20 demonstrations of the task and 22 with the lid on
# the can, §4.3.1); STUDY_EXTENDED=0 skips it.
# About 4 min on an idle 2-core machine (docs/performance.md).
# Then the study's own figures (Figure 7A, Table 4, Figures 10-11: the
# study's classifier only) over the seeds STUDY_SEEDS, each figure's mean and
# range appended to docs/results.md (about 30 s per seed).
# Last the per-task summary: one study of each other task with a study block
# (STUDY_TASKS; STUDY_TASK_PARTICIPANTS each, seed 1, svm_poly3, no Table 2;
# about 20 s per task), one row per task beside the trash study's seed 1.
STUDY_MODELS ?=
STUDY_EXTENDED ?= 1
STUDY_SEEDS ?= 1..5
STUDY_TASKS ?= tower sort clear_table
STUDY_TASK_PARTICIPANTS ?= 20
results: build
	$(BUILD)/bin/ilbert eval study pipelines/trash_disposal.yaml --participants 20 $(if $(filter 1,$(STUDY_EXTENDED)),--extended) --seed 1 $(if $(STUDY_MODELS),--models $(STUDY_MODELS)) --out $(BUILD)/results --force
	$(BUILD)/bin/ilbert eval study pipelines/trash_disposal.yaml --participants 20 --models svm_poly3 --seeds $(STUDY_SEEDS) --out $(BUILD)/results_seeds --force
	cat $(BUILD)/results/results.md > docs/results.md
	printf '\n' >> docs/results.md
	cat $(BUILD)/results_seeds/seeds.md >> docs/results.md
	mkdir -p docs/results && cp $(BUILD)/results/*.svg docs/results/
	for t in $(STUDY_TASKS); do $(BUILD)/bin/ilbert eval study pipelines/$$t.yaml --participants $(STUDY_TASK_PARTICIPANTS) --models svm_poly3 --seed 1 --out $(BUILD)/results_tasks/$$t --force || exit 1; done
	$(BUILD)/bin/ilbert eval tasks $(BUILD)/results $(addprefix $(BUILD)/results_tasks/,$(STUDY_TASKS)) --out $(BUILD)/results_tasks/tasks.md
	printf '\n' >> docs/results.md
	cat $(BUILD)/results_tasks/tasks.md >> docs/results.md

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

format:
	clang-format -i $(SOURCES)

format-check:
	@clang-format --dry-run --Werror $(SOURCES) || { echo "unformatted code: run 'make format'"; exit 1; }

clean:
	rm -rf $(BUILD) $(SAN_BUILD) $(FUZZ_BUILD)

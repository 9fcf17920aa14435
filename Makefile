# The two entry points of the README. Each installs what is missing, builds, then runs.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)

# `make fuzz`: every tests/fuzz/fuzz_*.cpp under libFuzzer, ASan and UBSan (clang, in
# $(FUZZ_BUILD_DIR)), one at a time, FUZZ_SECONDS each, over its seeds in
# tests/fuzz/corpus/<name>/. New inputs go to $(FUZZ_BUILD_DIR)/corpus/<name>/, crashes to
# $(FUZZ_BUILD_DIR)/artifacts/. Results: docs/reliability.md.
FUZZ_BUILD_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_FLAGS ?= -timeout=10 -rss_limit_mb=2048 -dict=tests/fuzz/json.dict

.PHONY: deps build test demo format clean fuzz

deps:
	./scripts/install-deps.sh

build: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

demo: build
	$(BUILD_DIR)/bin/unscene demo --out demo-out

fuzz:
	./scripts/install-deps.sh fuzz
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DUNSCENE_FUZZ=ON
	cmake --build $(FUZZ_BUILD_DIR) -j $(JOBS)
	set -e; for target in $(FUZZ_BUILD_DIR)/bin/fuzz_*; do \
	  name=$${target##*/fuzz_}; \
	  mkdir -p $(FUZZ_BUILD_DIR)/corpus/$$name $(FUZZ_BUILD_DIR)/artifacts tests/fuzz/corpus/$$name; \
	  echo "fuzz: $$name for $(FUZZ_SECONDS) s" >&2; \
	  $$target -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 $(FUZZ_FLAGS) \
	    -artifact_prefix=$(FUZZ_BUILD_DIR)/artifacts/$$name- \
	    $(FUZZ_BUILD_DIR)/corpus/$$name tests/fuzz/corpus/$$name; \
	done

format:
	clang-format -i $$(git ls-files '*.h' '*.cpp')

clean:
	rm -rf $(BUILD_DIR) $(FUZZ_BUILD_DIR)

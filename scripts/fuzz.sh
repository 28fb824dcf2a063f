#!/bin/bash
# The fuzz tests at CASES cases each (default 1,000,000; docs/fuzzing.md): the scene-text and
# argument-vector fuzzers of tests/tests/fuzz.rs and the city-file fuzzers of
# tests/tests/fuzz_cities.rs, each test binary built once and run at the lowest priority (so that a
# run of hours leaves the machine to others), each test under /usr/bin/time. Output goes to
# LOG_DIR (default target/fuzz-logs), one log a test. Run from the repository root.
set -euo pipefail
cases=${CASES:-1000000}
logs=${LOG_DIR:-target/fuzz-logs}
mkdir -p "$logs"
for target in fuzz fuzz_cities; do
  bin=$(cargo test --release -p skyglow-tests --test "$target" --no-run 2>&1 |
    sed -n "s/.*Executable tests\/$target.rs (\(.*\))/\1/p")
  for test in $(cd tests && "../$bin" --list 2>/dev/null | sed -n 's/: test$//p' | grep -E '^(random|mutated)_'); do
    echo "$target::$test: $cases cases, log $logs/$test.log"
    (cd tests && SKYGLOW_FUZZ_CASES=$cases /usr/bin/time -f "wall %e s, user %U s, peak %M KB" \
      nice -n 19 "../$bin" --exact "$test" --nocapture) >"$logs/$test.log" 2>&1 ||
      echo "  FAILED: see $logs/$test.log"
    grep -E '^[0-9]+ (.* cases|argument vectors)|^wall' "$logs/$test.log" | sed 's/^/  /'
  done
done

#!/bin/bash
# What reading a big cities file costs (docs/fuzzing.md, "Big inputs"): a CSV of ROWS generated
# rows (default: 1,000,000 and 10,000,000) written to a scratch file and read through the file
# entry (read_cities_file) by the ignored test ten_million_rows_read_within_the_stated_memory,
# under /usr/bin/time -v; prints the test's own line (read time, peak resident memory, bytes a
# row) and the process's peak resident set. Run from the repository root.
set -euo pipefail
rows=${ROWS:-"1000000 10000000"}
bin=$(cargo test --release -p skyglow-tests --test fuzz_cities --no-run 2>&1 |
  sed -n 's/.*Executable tests\/fuzz_cities.rs (\(.*\))/\1/p')
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for n in $rows; do
  (cd tests && SKYGLOW_CITY_ROWS=$n /usr/bin/time -v -o "$out" "../$bin" --ignored --exact \
    ten_million_rows_read_within_the_stated_memory --nocapture 2>&1) | grep ' rows ('
  awk '/Maximum resident/ { printf "  process peak resident set: %.0f MB\n", $6 * 1024 / 1e6 }
       /Elapsed/ { print "  process wall time: " $8 }' "$out"
done

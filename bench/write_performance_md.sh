#!/usr/bin/env bash
# Runs the benchmarks (Release build) and puts their new tables into docs/performance.md.
# Each "## NAME_bench" section's first code block is replaced by that benchmark's output;
# the prose around the tables (the dates at the top, "What the tables say", the note on
# each run) is kept as it is, for whoever runs this to bring up to date by hand. A
# benchmark without a section gets one at the end.
# Usage: bench/write_performance_md.sh [REGEX]   (after scripts/build)
#   REGEX picks the benchmark programs by name (default: all), e.g. 'tracer|render'.
#   FACETLAB_BUILD_DIR (default build) is the build whose bin/*_bench run.
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/performance.md
build_dir="${FACETLAB_BUILD_DIR:-build}"
pick="${1:-.}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

ran=0
for b in "$build_dir"/bin/*_bench; do
  [ -x "$b" ] || continue
  name=$(basename "$b")
  [[ "$name" =~ $pick ]] || continue
  echo "running $name" >&2
  "$b" --benchmark_min_time=0.2 2>/dev/null | sed -n '/^Benchmark/,$p' >"$work/$name"
  ran=$((ran + 1))
done
if [ "$ran" -eq 0 ]; then
  echo "write_performance_md.sh: no benchmark in $build_dir/bin matches '$pick' (run scripts/build)" >&2
  exit 1
fi

# Copy the document, swapping the first code block of each section whose benchmark ran;
# the sections found are listed in $work/found. The copy is made next to the document, so
# that the last step replaces it by a rename: never a half-written file.
next="$out.new"
trap 'rm -rf "$work" "$next"' EXIT
awk -v dir="$work" '
  /^## / {
    section = substr($0, 4)
    pending = (system("test -f \"" dir "/" section "\"") == 0)
    if (pending) print section > (dir "/found")
    print
    next
  }
  skipping {
    if ($0 ~ /^```/) { print; skipping = 0 }
    next
  }
  pending && /^```/ {
    print
    file = dir "/" section
    while ((getline line < file) > 0) print line
    close(file)
    pending = 0
    skipping = 1
    next
  }
  { print }
' "$out" >"$next"
touch "$work/found"
for table in "$work"/*_bench; do
  name=$(basename "$table")
  grep -qx "$name" "$work/found" && continue
  # The backquotes are Markdown's code fence, not a command substitution.
  # shellcheck disable=SC2016
  printf '\n## %s\n\n```\n%s\n```\n' "$name" "$(cat "$table")" >>"$next"
done
mv "$next" "$out"
echo "wrote the tables of $ran benchmark(s) into $out; bring its dates and prose up to date" >&2

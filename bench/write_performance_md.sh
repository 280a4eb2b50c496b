#!/usr/bin/env bash
# Runs the benchmarks (Release build) and puts their new tables into docs/performance.md.
# Each "## NAME_bench" section's first code block is replaced by that benchmark's output,
# condensed: one aligned table per benchmark family (the family name, then a column per
# argument, the CPU time per iteration and a column per counter; counters to 3 significant
# digits, Google Benchmark's k/m/u suffixes written out). Lines a benchmark prints besides
# its rows (reconstruct_bench's demo-fit table) are kept as they are. Everything else in
# the document, the prose of each section included, is kept as it is: whoever runs this
# reads the new tables and brings the "What the tables say" lines up to date by hand.
# A benchmark without a section gets one at the end.
# Usage: bench/write_performance_md.sh [REGEX]   (after scripts/build)
#   REGEX picks the benchmark programs by name (default: all), e.g. 'tracer|render'.
#   FACETLAB_BUILD_DIR (default build) is the build whose bin/*_bench run.
#   FACETLAB_CONDENSE_ONLY=FILE only condenses FILE (raw console output) to stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/performance.md
build_dir="${FACETLAB_BUILD_DIR:-build}"
pick="${1:-.}"

# Google Benchmark console output -> one aligned table per benchmark family.
condense() {
  awk '
  function num(v,   m, x, i, d) {
    m = substr(v, length(v))
    x = v
    if (m == "k") x = substr(v, 1, length(v) - 1) * 1e3
    else if (m == "M") x = substr(v, 1, length(v) - 1) * 1e6
    else if (m == "G") x = substr(v, 1, length(v) - 1) * 1e9
    else if (m == "m") x = substr(v, 1, length(v) - 1) * 1e-3
    else if (m == "u") x = substr(v, 1, length(v) - 1) * 1e-6
    else if (m == "n") x = substr(v, 1, length(v) - 1) * 1e-9
    else if (v !~ /^[-+0-9.eE]+$/) return v
    x += 0
    i = sprintf("%.0f", x)
    d = x - i
    if ((d < 0 ? -d : d) <= 1e-9 * (x < 0 ? -x : x) && (x < 0 ? -x : x) < 1e7) return i
    return sprintf("%.3g", x)
  }
  # Splits a column name at underscores into at most 3 lines, as narrow as it can.
  function stack(name, c,   words, nw, L, i, line, k, ok) {
    nw = split(name, words, "_")
    L = 0
    for (i = 1; i <= nw; i++) if (length(words[i]) > L) L = length(words[i])
    for (;; L++) {
      k = 1; line = words[1]; ok = 1
      for (i = 2; i <= nw; i++) {
        if (length(line) + 1 + length(words[i]) <= L) line = line "_" words[i]
        else { part[c, k] = line; k++; line = words[i] }
      }
      part[c, k] = line
      if (k <= 3) break
    }
    lines[c] = k
    return L
  }
  function flush(   c, r, w, line, h, k, maxlines) {
    if (nrows == 0) return
    if (printed) print ""
    printed = 1
    print family
    maxlines = 1
    for (c = 1; c <= ncols; c++) {
      w[c] = stack(col[c], c)
      if (lines[c] > maxlines) maxlines = lines[c]
      for (r = 1; r <= nrows; r++)
        if (length(cell[r, c]) > w[c]) w[c] = length(cell[r, c])
    }
    for (h = 1; h <= maxlines; h++) {
      line = ""
      for (c = 1; c <= ncols; c++) {
        k = h - (maxlines - lines[c])
        line = line sprintf("%-" w[c] "s", k >= 1 ? part[c, k] : "") (c < ncols ? " " : "")
      }
      sub(/ +$/, "", line)
      print line
    }
    for (r = 1; r <= nrows; r++) {
      line = ""
      for (c = 1; c <= ncols; c++)
        line = line sprintf("%-" w[c] "s", (r, c) in cell ? cell[r, c] : "-") (c < ncols ? " " : "")
      sub(/ +$/, "", line)
      print line
    }
    nrows = 0; ncols = 0
    delete col; delete colidx; delete cell; delete part; delete lines
  }
  function column(name) {
    if (!(name in colidx)) { colidx[name] = ++ncols; col[ncols] = name }
    return colidx[name]
  }
  /^Benchmark / || /^---/ { next }
  $1 ~ /^BM_/ && NF >= 6 && $3 ~ /^(ns|us|ms|s)$/ {
    n = split($1, seg, "/")
    fam = substr(seg[1], 4)
    if (fam != family) { flush(); family = fam }
    r = ++nrows
    pos = 0
    for (i = 2; i <= n; i++) {
      if (seg[i] ~ /^(iterations|min_time|repeats|real_time|threads):?/) continue
      if (index(seg[i], ":") > 0) {
        k = substr(seg[i], 1, index(seg[i], ":") - 1)
        cell[r, column(k)] = substr(seg[i], index(seg[i], ":") + 1)
      } else {
        cell[r, column("arg" (++pos))] = seg[i]
      }
    }
    cpu = $4 " " $5
    if ($5 == "ms" && $4 >= 1000) cpu = sprintf("%.3g s", $4 / 1000)
    cell[r, column("cpu")] = cpu
    for (i = 7; i <= NF; i++) {
      eq = index($i, "=")
      if (eq == 0) continue
      cell[r, column(substr($i, 1, eq - 1))] = num(substr($i, eq + 1))
    }
    next
  }
  { flush(); family = ""; print; printed = 1 }
  END { flush() }
  ' "$@"
}

if [ -n "${FACETLAB_CONDENSE_ONLY:-}" ]; then
  condense "$FACETLAB_CONDENSE_ONLY"
  exit 0
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

ran=0
for b in "$build_dir"/bin/*_bench; do
  [ -x "$b" ] || continue
  name=$(basename "$b")
  [[ "$name" =~ $pick ]] || continue
  echo "running $name" >&2
  "$b" --benchmark_min_time=0.2 2>/dev/null | sed -n '/^Benchmark/,$p' >"$work/$name.raw"
  condense "$work/$name.raw" >"$work/$name"
  rm "$work/$name.raw"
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
echo "wrote the tables of $ran benchmark(s) into $out; bring its \"What the tables say\" up to date" >&2

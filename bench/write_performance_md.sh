#!/usr/bin/env bash
# Runs the benchmarks (Release build) and rewrites docs/performance.md with their tables.
# Usage: bench/write_performance_md.sh   (after scripts/build)
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/performance.md
tmp=$(mktemp)
{
  echo "# Performance"
  echo
  echo "Measured with Google Benchmark on $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')),"
  echo "Release build, one thread, on $(date -u +%Y-%m-%d). Regenerate with"
  echo "\`bench/write_performance_md.sh\` after \`scripts/build\`."
  for b in build/bin/*_bench; do
    echo
    echo "## $(basename "$b")"
    echo
    case "$(basename "$b")" in
      reconstruct_bench)
        # Its sweeps run one fit per row (Iterations(1)); docs/reconstruction.md reads them.
        echo "inverse::reconstruct (issue 6): the demo photo (detection + fit), synthetic"
        echo "detections, the speed/accuracy trade on the demo photo's detections, the basin (8"
        echo "seeds per row), the round brilliant (one and two photos), the cut model and"
        echo "cut+facets, a tilted laser with and without its tilt fitted; then the demo fit facet"
        echo "by facet and the detector's centroid errors. docs/reconstruction.md explains the"
        echo "numbers. This section alone: \`build/bin/reconstruct_bench\` (about 20 minutes)."
        echo
        ;;
    esac
    echo '```'
    "$b" --benchmark_min_time=0.2 2>/dev/null | sed -n '/^Benchmark/,$p'
    echo '```'
  done
} >"$tmp"
mv "$tmp" "$out"
echo "wrote $out"

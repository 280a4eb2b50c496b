# Google Benchmark programs, one per stage; bench/write_performance_md.sh runs them and puts
# their tables into docs/performance.md.
set(facetlab_benchmarks
  calibrate_bench
  correspondence_bench
  detect_bench
  polygon_clip_bench
  prediction_bench
  reconstruct_bench
  render_bench
  tracer_bench)
foreach(name ${facetlab_benchmarks})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE facetlab_cli benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE FACETLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  facetlab_project_target(${name})
endforeach()

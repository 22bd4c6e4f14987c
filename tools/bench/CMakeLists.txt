find_package(benchmark REQUIRED)

# refmap_bench(name source libs...): a Google Benchmark binary in build/bin.
function(refmap_bench name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  refmap_strict(${name})
endfunction()

refmap_bench(scip_decode_bench scip_decode_bench.cpp refmap_scip_codec)
refmap_bench(prefilter2d_bench prefilter2d_bench.cpp refmap_pipeline)
refmap_bench(checkpoint_bench checkpoint_bench.cpp refmap_persistence)
refmap_bench(sim_render_bench sim_render_bench.cpp refmap_sim)
refmap_bench(slam2d_bench slam2d_bench.cpp refmap_slam)
refmap_bench(pipeline2d_bench pipeline2d_bench.cpp refmap_pipeline refmap_drivers refmap_sim)
target_compile_definitions(pipeline2d_bench PRIVATE REFMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
refmap_bench(sweep3d_bench sweep3d_bench.cpp refmap_sweep refmap_map3d)

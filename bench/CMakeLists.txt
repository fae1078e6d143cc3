# Google Benchmark programs: one per *_bench.cc file.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(loupe_${name} ${src})
  target_link_libraries(loupe_${name} PRIVATE loupe_assembly benchmark::benchmark)
  target_compile_definitions(loupe_${name} PRIVATE LOUPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  loupe_warnings(loupe_${name})
endforeach()

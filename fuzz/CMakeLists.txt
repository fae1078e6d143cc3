# Fuzz targets (issue 16; docs/reliability.md): one per kind of input a user hands loupe, in
# targets/. Built two ways from the same sources:
# - LOUPE_FUZZ=ON with clang (scripts/fuzz.sh): every library instrumented (top-level
#   CMakeLists.txt) and one libFuzzer program per target, loupe_fuzz_<name>, all under the
#   target loupe_fuzz_programs;
# - otherwise loupe_fuzz_replay, and a ctest FuzzReplay.<name> per target that replays its seeds
#   (seeds.txt) and the inputs kept from crashes and hangs (tests/fuzz/<name>/).
file(GLOB LOUPE_FUZZ_TARGET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/targets/*.cc)
set(LOUPE_FUZZ_SUPPORT ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_input_file.cc)

function(loupe_fuzz_setup target)
  # Session replay and reports need assembly, which brings every module they read with.
  target_link_libraries(${target} PRIVATE loupe_assembly)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE LOUPE_FUZZ_ASSET_DIR="${PROJECT_SOURCE_DIR}/assets")
  loupe_warnings(${target})
endfunction()

if(LOUPE_FUZZ)
  add_custom_target(loupe_fuzz_programs)
  foreach(source ${LOUPE_FUZZ_TARGET_SOURCES})
    get_filename_component(name ${source} NAME_WE)
    add_executable(loupe_fuzz_${name} ${source} ${LOUPE_FUZZ_SUPPORT})
    loupe_fuzz_setup(loupe_fuzz_${name})
    target_compile_definitions(loupe_fuzz_${name} PRIVATE LOUPE_LIBFUZZER)
    target_link_options(loupe_fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(loupe_fuzz_programs loupe_fuzz_${name})
  endforeach()
else()
  add_executable(loupe_fuzz_replay replay_main.cc ${LOUPE_FUZZ_TARGET_SOURCES} ${LOUPE_FUZZ_SUPPORT})
  loupe_fuzz_setup(loupe_fuzz_replay)
  if(LOUPE_BUILD_TESTS)
    # seeds.txt: "<target> <path>" lines, the path relative to the source tree or absolute.
    file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/seeds.txt seed_lines REGEX "^[a-z]")
    foreach(source ${LOUPE_FUZZ_TARGET_SOURCES})
      get_filename_component(name ${source} NAME_WE)
      set(paths "")
      foreach(line ${seed_lines})
        if(line MATCHES "^${name} +(.+)$")
          cmake_path(ABSOLUTE_PATH CMAKE_MATCH_1 BASE_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE path)
          list(APPEND paths ${path})
        endif()
      endforeach()
      if(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/tests/fuzz/${name})
        list(APPEND paths ${PROJECT_SOURCE_DIR}/tests/fuzz/${name})
      endif()
      if(NOT paths)
        message(FATAL_ERROR "fuzz target ${name} has no seed in fuzz/seeds.txt")
      endif()
      add_test(NAME FuzzReplay.${name} COMMAND loupe_fuzz_replay ${name} ${paths})
      set_tests_properties(FuzzReplay.${name} PROPERTIES LABELS fuzz)
    endforeach()
  endif()
endif()

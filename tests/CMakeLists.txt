include(GoogleTest)

# ctest -j starts the tests it knows to be long first, from the costs of earlier runs; a fresh
# build has none and would start the 200 s GUI procedure among the last. It starts from the costs
# measured here (ctest_costs.txt: name, runs, seconds of the tests over 3 s; ctest skips a name with
# a space in it) and keeps its own after.
set(cost_file ${CMAKE_BINARY_DIR}/Testing/Temporary/CTestCostData.txt)
if(NOT EXISTS ${cost_file})
  configure_file(ctest_costs.txt ${cost_file} COPYONLY)
endif()

# One test executable per test folder, with one ctest label. The repository is found through
# ctest's environment (LOUPE_SOURCE_DIR), never relative to the working directory; programs of the
# build tree are compiled in as absolute paths (LOUPE_EXE). gtest_discover_tests splits property
# values at ';', so each test gets one label and one environment variable.
function(loupe_add_test_dir dir label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  string(REPLACE "/" "_" exe ${dir})
  set(exe loupe_${exe}_tests)
  add_executable(${exe} ${sources})
  target_link_libraries(${exe} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(LOUPE_TSAN)
    target_sources(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tsan_serial_opencv.cc)
  endif()
  loupe_warnings(${exe})
  # A suite whose SetUpTestSuite does costly work for all its tests (a Jacobian calibration) runs
  # as one ctest entry, in one process, so that the work is done once: LOUPE_WHOLE_SUITES_<exe>.
  set(whole ${LOUPE_WHOLE_SUITES_${exe}})
  set(filter "")
  if(whole)
    list(TRANSFORM whole APPEND ".*" OUTPUT_VARIABLE patterns)
    list(JOIN patterns ":" filter)
    set(filter "-${filter}")
    foreach(suite IN LISTS whole)
      add_test(NAME ${suite}.WholeSuite COMMAND ${exe} --gtest_filter=${suite}.*)
      set_tests_properties(${suite}.WholeSuite PROPERTIES LABELS "${label}"
        ENVIRONMENT "LOUPE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    endforeach()
  endif()
  gtest_discover_tests(${exe}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    TEST_FILTER "${filter}"
    PROPERTIES
      LABELS "${label}"
      ENVIRONMENT "LOUPE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

loupe_add_test_dir(core core loupe_core)
loupe_add_test_dir(render render loupe_render)
loupe_add_test_dir(render/gl gl loupe_render)
loupe_add_test_dir(hw hw loupe_hw)
loupe_add_test_dir(hw/gl gl loupe_hw)
loupe_add_test_dir(calib calib loupe_calib)
loupe_add_test_dir(calib/gl gl loupe_calib loupe_hw)
loupe_add_test_dir(tracking tracking loupe_tracking)
loupe_add_test_dir(tracking/gl gl loupe_tracking loupe_hw)
loupe_add_test_dir(assembly assembly loupe_assembly)
# Paper 000's procedure tests share one Jacobian calibration (about 60 s).
set(LOUPE_WHOLE_SUITES_loupe_assembly_gl_tests Align000OnTheBench)
loupe_add_test_dir(assembly/gl gl loupe_assembly)
loupe_add_test_dir(tools tools loupe_render)
# The model generator's builders, checked in memory (tools/make_models).
target_link_libraries(loupe_tools_tests PRIVATE loupe_model_builders)
# The generator itself, for the regenerate-and-compare test.
add_dependencies(loupe_tools_tests loupe_make_models)
target_compile_definitions(loupe_tools_tests PRIVATE
  LOUPE_MAKE_MODELS_EXE="$<TARGET_FILE:loupe_make_models>")
# The operator window under Xvfb; its screenshots are kept as test artefacts.
loupe_add_test_dir(ui gl loupe_ui)
if(TARGET loupe_ui_tests)
  target_compile_definitions(loupe_ui_tests PRIVATE LOUPE_TEST_ARTIFACT_DIR="${CMAKE_BINARY_DIR}/test_artifacts")
endif()
loupe_add_test_dir(app gl loupe_render)
if(TARGET loupe_app_tests)
  add_dependencies(loupe_app_tests loupe)
  target_link_libraries(loupe_app_tests PRIVATE loupe_assembly)
  target_compile_definitions(loupe_app_tests PRIVATE LOUPE_EXE="$<TARGET_FILE:loupe>"
    LOUPE_SOURCE_DIR_FALLBACK="${PROJECT_SOURCE_DIR}")
endif()
# The Debian package, installed into a scratch root and run with the source tree out of reach
# (issue 18); needs the loupe binary and its generated man page and completion.
add_test(NAME InstalledPackage.RunsFromAnyFolderWithTheSourceTreeOutOfReach
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/installed_package_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(InstalledPackage.RunsFromAnyFolderWithTheSourceTreeOutOfReach PROPERTIES
  LABELS install SKIP_RETURN_CODE 77 TIMEOUT 300)

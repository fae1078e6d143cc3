include(GoogleTest)

# One test executable per test folder. Test data is found through environment variables set
# here (never relative to the working directory): LOUPE_SOURCE_DIR, LOUPE_BINARY_DIR.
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
  loupe_warnings(${exe})
  gtest_discover_tests(${exe}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES
      LABELS "${label}"
      ENVIRONMENT "LOUPE_SOURCE_DIR=${PROJECT_SOURCE_DIR};LOUPE_BINARY_DIR=${PROJECT_BINARY_DIR};LOUPE_EXE=$<TARGET_FILE:loupe>")
endfunction()

loupe_add_test_dir(core core loupe_core)
loupe_add_test_dir(render render loupe_render)
loupe_add_test_dir(render/gl "render;gl" loupe_render)
loupe_add_test_dir(tools tools loupe_render)
loupe_add_test_dir(app "app;gl" loupe_render)

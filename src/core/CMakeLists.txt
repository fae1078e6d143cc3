# loupe_core: geometry, cameras, lines, poses, config, errors. Includes nothing else of the project.
file(GLOB LOUPE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
# The version and git commit (core/build_info.h), refreshed at every build, rewritten only on change.
set(LOUPE_BUILD_INFO ${CMAKE_CURRENT_BINARY_DIR}/build_info_generated.cc)
add_custom_target(loupe_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUTPUT=${LOUPE_BUILD_INFO} -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${LOUPE_BUILD_INFO}
  COMMENT "Recording the version and git commit")
add_library(loupe_core ${LOUPE_CORE_SOURCES} ${LOUPE_BUILD_INFO})
add_dependencies(loupe_core loupe_build_info)
target_include_directories(loupe_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(loupe_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(loupe_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
loupe_warnings(loupe_core)

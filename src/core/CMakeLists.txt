# loupe_core: geometry, cameras, lines, poses, config, errors. Includes nothing else of the project.
file(GLOB LOUPE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(loupe_core ${LOUPE_CORE_SOURCES})
target_include_directories(loupe_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(loupe_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(loupe_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
loupe_warnings(loupe_core)

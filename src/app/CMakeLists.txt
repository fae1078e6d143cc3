# The `loupe` command line: a thin front end with one subcommand per job.
file(GLOB LOUPE_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(loupe ${LOUPE_APP_SOURCES})
target_link_libraries(loupe PRIVATE loupe_ui loupe_assembly CLI11::CLI11)
target_include_directories(loupe PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(loupe PRIVATE LOUPE_BUILT_ASSET_DIR="${PROJECT_SOURCE_DIR}/assets")
loupe_warnings(loupe)

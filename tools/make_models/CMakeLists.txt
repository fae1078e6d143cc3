# Generator of the parametric CAD models of both papers' parts (writes assets/models/*.glb).
# The builders are a library so that tests/tools can check their geometry in memory.
file(GLOB LOUPE_MODEL_BUILDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM LOUPE_MODEL_BUILDER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(loupe_model_builders STATIC ${LOUPE_MODEL_BUILDER_SOURCES})
target_include_directories(loupe_model_builders PUBLIC ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(loupe_model_builders PUBLIC loupe_render)
loupe_warnings(loupe_model_builders)

add_executable(loupe_make_models main.cc)
target_link_libraries(loupe_make_models PRIVATE loupe_model_builders CLI11::CLI11)
loupe_warnings(loupe_make_models)

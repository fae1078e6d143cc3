# Generator of the parametric CAD models of both papers' parts (writes assets/models/*.glb).
file(GLOB LOUPE_MAKE_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(LOUPE_MAKE_MODELS_SOURCES)
  add_executable(loupe_make_models ${LOUPE_MAKE_MODELS_SOURCES})
  target_link_libraries(loupe_make_models PRIVATE loupe_render CLI11::CLI11)
  loupe_warnings(loupe_make_models)
endif()

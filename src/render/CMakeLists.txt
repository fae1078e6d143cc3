# loupe_render: OpenGL (EGL headless / GLFW), models and their files, scenes, overlay. Only core below.
file(GLOB LOUPE_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
file(GLOB LOUPE_SHADER_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.vert
     ${PROJECT_SOURCE_DIR}/shaders/*.frag)
set(LOUPE_EMBEDDED_SHADERS ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cc)
add_custom_command(
  OUTPUT ${LOUPE_EMBEDDED_SHADERS}
  COMMAND ${CMAKE_COMMAND} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders
          -DOUTPUT=${LOUPE_EMBEDDED_SHADERS} -P ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${LOUPE_SHADER_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding shaders")
add_library(loupe_render ${LOUPE_RENDER_SOURCES} ${LOUPE_EMBEDDED_SHADERS})
target_link_libraries(loupe_render PUBLIC loupe_core
  PRIVATE TinyGLTF::TinyGLTF assimp::assimp OpenGL::OpenGL OpenGL::EGL glfw)
loupe_warnings(loupe_render)

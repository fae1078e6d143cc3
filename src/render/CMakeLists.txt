# loupe_render: OpenGL (EGL headless / GLFW), models and their files, scenes, overlay. Only core below.
file(GLOB LOUPE_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(loupe_render ${LOUPE_RENDER_SOURCES})
target_link_libraries(loupe_render PUBLIC loupe_core
  PRIVATE TinyGLTF::TinyGLTF assimp::assimp OpenGL::OpenGL OpenGL::EGL glfw)
loupe_warnings(loupe_render)

# loupe_ui: the operator's window (Dear ImGui 1.86 with its GLFW and OpenGL 3 backends, from
# Debian's libimgui-dev) over the workstation model of loupe_assembly.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
loupe_add_module(loupe_ui loupe_assembly loupe_render loupe_core)
target_link_libraries(loupe_ui PUBLIC PkgConfig::IMGUI glfw OpenGL::OpenGL ${CMAKE_DL_LIBS})
target_include_directories(loupe_ui PUBLIC ${PROJECT_SOURCE_DIR}/src)

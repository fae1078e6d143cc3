# loupe_hw: device interfaces, the motion layer, the simulated bench and real drivers.
# Below it only render and core.
file(GLOB LOUPE_HW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(loupe_hw ${LOUPE_HW_SOURCES})
target_link_libraries(loupe_hw PUBLIC loupe_render loupe_core)
# GenICam cameras (aravis_camera.cc); Aravis and glib stay out of the public headers.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
target_link_libraries(loupe_hw PRIVATE PkgConfig::ARAVIS)
loupe_warnings(loupe_hw)
# The sensor noise's per-pixel loop (a sqrt per pixel) vectorises only when sqrt need not set
# errno; nothing in loupe reads errno after a math function.
target_compile_options(loupe_hw PRIVATE -fno-math-errno)

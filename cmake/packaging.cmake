# Installing loupe (cmake --install build --prefix P) and its Debian package (scripts/package.sh):
#   P/bin/loupe, P/share/loupe/{benches,scenes,models}, P/share/doc/loupe/, P/share/man/man1/loupe.1,
#   P/share/bash-completion/completions/loupe. The shaders are built into the binary.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/loupe)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME loupe)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "AR workstation for microscope-guided microassembly")
set(CPACK_PACKAGE_DESCRIPTION
    "loupe aligns long cylindrical components under three microscopes and guides peg-in-hole\n"
    "insertion with an augmented-reality overlay from a calibrated OpenGL virtual camera. With no\n"
    "hardware attached it runs on a simulated bench (headless through EGL, or in a window).")
set(CPACK_PACKAGE_CONTACT "loupe developers <loupe@localhost>")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Depends: the libraries the binary links, found by dpkg-shlibdeps, and Mesa's EGL and DRI drivers,
# which glvnd's libEGL loads at run time (headless llvmpipe, or a GPU's), so no ELF names them.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libegl-mesa0, libgl1-mesa-dri")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "xvfb, aravis-tools")
include(CPack)

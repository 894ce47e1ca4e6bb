# Installation and the Debian package: `cpack -G DEB` in build/ makes dot3_<version>_amd64.deb
# with dot3 and dot3d in /usr/bin, man pages made from their --help texts, the systemd unit
# dot3d.service and its settings file /etc/default/dot3d. README "Install the Debian package".
include(GNUInstallDirs)

install(TARGETS dot3_cli dot3d RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Man pages from the binaries' own --help, so they cannot drift from what the programs say.
set(dot3_sections "--help" "render --help" "tangents --help" "lint --help" "diff --help" "batch --help"
                  "info --help")
set(man_dir ${CMAKE_CURRENT_BINARY_DIR}/man)
add_custom_command(
  OUTPUT ${man_dir}/dot3.1.gz ${man_dir}/dot3d.1.gz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${man_dir}
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:dot3_cli> -DNAME=dot3 "-DSECTIONS=${dot3_sections}"
          -DVERSION=${PROJECT_VERSION} -DOUT=${man_dir}/dot3.1 -P ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:dot3d> -DNAME=dot3d -DSECTIONS=--help
          -DVERSION=${PROJECT_VERSION} -DOUT=${man_dir}/dot3d.1 -P ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
  # Debian installs man pages compressed; -n leaves the name and time out, so the bytes repeat.
  COMMAND gzip -9nf ${man_dir}/dot3.1 ${man_dir}/dot3d.1
  DEPENDS dot3_cli dot3d ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
  COMMENT "Writing the dot3 and dot3d man pages from their --help"
  VERBATIM)
add_custom_target(dot3_man ALL DEPENDS ${man_dir}/dot3.1.gz ${man_dir}/dot3d.1.gz)
install(FILES ${man_dir}/dot3.1.gz ${man_dir}/dot3d.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# The unit goes where Debian's packages put theirs (/usr/lib/systemd/system with usrmerge), the
# settings in /etc/default, a conffile that upgrades keep.
install(FILES dot3d.service DESTINATION lib/systemd/system)
install(FILES dot3d.default DESTINATION /etc/default RENAME dot3d)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME dot3)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "dot3 maintainers <dot3@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "bump-mapped 3D asset renderer: CLI (dot3) and HTTP service (dot3d)")
set(CPACK_PACKAGE_DESCRIPTION
    "dot3 renders glTF 2.0 / GLB assets and dot3 scene documents headlessly through EGL and OpenGL \
(Mesa llvmpipe or a GPU), computes texture-space bases (MikkTSpace), lints assets and compares renders. \
dot3d serves the same over HTTP.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT) # dot3_<version>_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
# Library dependencies come from dpkg-shlibdeps. Mesa's EGL and GL drivers are loaded by libglvnd
# at run time, so no linked library names them: without them there is no renderer.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libegl-mesa0, libgl1-mesa-dri")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "curl")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_SOURCE_DIR}/debian/conffiles
                                       ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst
                                       ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm
                                       ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)

# Installation layout and the CPack Debian package:
#   bin/needlesteer, bin/needlesteer-console (app/), share/needlesteer/config/*.json,
#   the desktop entry, the icon (SVG + 256 px PNG) and the AppStream metainfo.
# Build it with scripts/package-test.sh (or: cmake --preset release && cpack -G DEB in build/release).
include(GNUInstallDirs)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/config DESTINATION ${CMAKE_INSTALL_DATADIR}/needlesteer
        FILES_MATCHING PATTERN "*.json")

set(NEEDLESTEER_APP_ID org.needlesteer.NeedleSteer)
set(NEEDLESTEER_RELEASE_DATE "2026-12-12" CACHE STRING "Release date written into the AppStream metainfo")
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/${NEEDLESTEER_APP_ID}.metainfo.xml.in
               ${CMAKE_CURRENT_BINARY_DIR}/${NEEDLESTEER_APP_ID}.metainfo.xml @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${NEEDLESTEER_APP_ID}.metainfo.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/metainfo)
if(NEEDLESTEER_BUILD_UI)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/${NEEDLESTEER_APP_ID}.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/needlesteer.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/needlesteer.png DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/256x256/apps)
endif()

set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "needlesteer")
set(CPACK_PACKAGE_VENDOR "NeedleSteer maintainers")
set(CPACK_PACKAGE_CONTACT "NeedleSteer maintainers <maintainers@needlesteer.invalid>")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Operator console of a 4-DOF master-slave needle-steering robot")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT) # needlesteer_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_PACKAGE_PRIORITY "optional")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "Operator console of a 4-DOF master-slave needle-steering robot\n"
    " A Qt 6 console and a headless command-line tool: 1 kHz teleoperation over CANopen\n"
    " (SocketCAN or a simulated rig), force reflection, a safety supervisor, session\n"
    " recording in SQLite with replay, CSV export and PDF reports.")
# Library dependencies come from dpkg-shlibdeps (dpkg-dev); what is loaded at run time without
# being linked is listed: Qt's platform plugins (offscreen for reports, xcb for the console) and
# the fonts the reports are set in.
find_program(NEEDLESTEER_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(NEEDLESTEER_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  message(STATUS "dpkg-shlibdeps not found (install dpkg-dev): Debian dependencies are listed by hand")
  set(NEEDLESTEER_MANUAL_DEPENDS "libc6, libstdc++6, libsqlite3-0, zlib1g, libgdcm3.0, libqt6core6, libopenigtlink1.11")
  if(NEEDLESTEER_BUILD_UI)
    string(APPEND NEEDLESTEER_MANUAL_DEPENDS ", libqt6gui6, libqt6widgets6")
  endif()
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "qt6-qpa-plugins, fonts-dejavu-core")
if(NEEDLESTEER_MANUAL_DEPENDS)
  string(PREPEND CPACK_DEBIAN_PACKAGE_DEPENDS "${NEEDLESTEER_MANUAL_DEPENDS}, ")
endif()
include(CPack)

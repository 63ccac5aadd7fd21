# The headless command-line tool and the GUI entry point.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(needlesteer ${CLI_SOURCES})
# `needlesteer report` draws the PDF with ui/report (Qt Gui); the CLI links no widgets and no VTK
# (test cli_links_no_vtk).
target_link_libraries(needlesteer PRIVATE needlesteer_hardware needlesteer_report needlesteer_warnings)
install(TARGETS needlesteer RUNTIME DESTINATION bin)

if(NEEDLESTEER_BUILD_UI)
  add_executable(needlesteer-console needlesteer_console.cpp)
  target_link_libraries(needlesteer-console PRIVATE needlesteer_ui needlesteer_warnings)
  install(TARGETS needlesteer-console RUNTIME DESTINATION bin)
endif()

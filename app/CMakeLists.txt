# The headless command-line tool, the GUI entry point, the application layer (console/) and the
# window composed with it (window/).
add_subdirectory(console)
if(NEEDLESTEER_BUILD_UI)
  add_subdirectory(window)
endif()

file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(needlesteer ${CLI_SOURCES})
target_link_libraries(needlesteer PRIVATE needlesteer_hardware needlesteer_warnings)
if(NEEDLESTEER_BUILD_UI)
  # `needlesteer report` draws the PDF with the UI library's report writer.
  target_link_libraries(needlesteer PRIVATE needlesteer_ui)
  target_compile_definitions(needlesteer PRIVATE NEEDLESTEER_HAS_UI=1)
endif()
install(TARGETS needlesteer RUNTIME DESTINATION bin)

if(NEEDLESTEER_BUILD_UI)
  add_executable(needlesteer-console needlesteer_console.cpp)
  target_link_libraries(needlesteer-console PRIVATE needlesteer_console_window needlesteer_warnings)
  install(TARGETS needlesteer-console RUNTIME DESTINATION bin)
endif()

# The headless command-line tool, the GUI entry point, the application layer (console/) and the
# window composed with it (window/).
# The sanitizer builds (CI's asan and tsan steps) compile the application layer at -O0: the
# sanitizers see every access, and it compiles in about half the CPU time (tests/CMakeLists.txt:
# the same for the test files). The libraries below keep their preset's optimisation.
if(NEEDLESTEER_SANITIZE)
  add_compile_options(-O0)
endif()
add_subdirectory(console)
if(NEEDLESTEER_BUILD_UI)
  add_subdirectory(window)
endif()
add_subdirectory(scenario)
# The CLI's shared option, number and I/O layer (and master-fk's per-line function), a library
# so that tests and benchmarks call it directly.
add_library(needlesteer_cli_io STATIC
  cli/cli_common.cpp
  cli/cli_options.cpp
  cli/master_fk_line.cpp)
target_link_libraries(needlesteer_cli_io PUBLIC needlesteer_scenario needlesteer_hardware PRIVATE needlesteer_warnings)
needlesteer_layer(needlesteer_cli_io LAYER app)
if(NEEDLESTEER_FUZZ)
  # tests/fuzz/fuzz_batch_lines reads lines through it: libFuzzer's coverage instrumentation.
  target_compile_options(needlesteer_cli_io PRIVATE -fsanitize=fuzzer-no-link)
endif()
add_executable(needlesteer
  cli/main.cpp
  cli/cmd_bench.cpp
  cli/cmd_check_config.cpp
  cli/cmd_igtl_probe.cpp
  cli/cmd_image.cpp
  cli/cmd_master.cpp
  cli/cmd_plan.cpp
  cli/cmd_report.cpp
  cli/cmd_rig_sim.cpp
  cli/cmd_scenario.cpp
  cli/cmd_session.cpp
  cli/cmd_session_trace.cpp
  cli/cmd_set_engineer_pin.cpp
  cli/cmd_slave.cpp
  cli/registration_file.cpp)
# `needlesteer report` draws the PDF with ui/report (Qt Gui); the CLI links no widgets and no VTK
# (test cli_links_no_vtk).
target_link_libraries(needlesteer PRIVATE needlesteer_cli_io needlesteer_scenario needlesteer_hardware
  needlesteer_igtl_feed needlesteer_report needlesteer_warnings)
# `needlesteer bench-igtl` measures the server against clients on libopenigtlink's own classes
# (Debian's libopenigtlink-dev 1.11; its config file defines variables only).
find_package(OpenIGTLink REQUIRED NO_MODULE)
find_library(NEEDLESTEER_OPENIGTLINK_LIBRARY OpenIGTLink HINTS ${OpenIGTLink_LIBRARY_DIRS} REQUIRED)
target_include_directories(needlesteer SYSTEM PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
target_link_libraries(needlesteer PRIVATE ${NEEDLESTEER_OPENIGTLINK_LIBRARY})
needlesteer_layer(needlesteer LAYER app)
install(TARGETS needlesteer RUNTIME DESTINATION bin)

if(NEEDLESTEER_BUILD_UI)
  add_executable(needlesteer-console needlesteer_console.cpp)
  target_link_libraries(needlesteer-console PRIVATE needlesteer_console_window needlesteer_warnings)
  needlesteer_layer(needlesteer-console LAYER app)
  install(TARGETS needlesteer-console RUNTIME DESTINATION bin)
endif()

# One Qt Test executable per area: tests/tst_<area>.cpp -> test_<area>, run by CTest.
set(CMAKE_AUTOMOC ON)
# The test areas: tests/tst_<area>.cpp each (a new test file is added to this list).
# ui_* link the UI (with the app layer composed into the window), app_* the app layer alone (built
# without the UI too); labels come from the name (ui, gl, cli) and default to "unit".
set(TEST_AREAS
  app_console_options app_console_stack app_measurement
  can_bus_load can_candump can_canutils can_error can_loopback can_socketcan canopen_boot
  canopen_cia402 canopen_codec canopen_manager canopen_rig canopen_sdo cli_check_config
  cli_engineer_pin cli_io cli_master cli_numbers cli_pin_hostile cli_rig cli_scenario cli_session
  cli_session_trace cli_slave cli_trace_hostile config_engineer config_hostile config_reader
  control_config control_loop force_path frozen_encoder guidance master_haptics master_kinematics
  procedure report_data report_layout rt rt_alloc safety scenario session_crash session_hostile session_recording session_replay
  session_trace sim_rig slave_kinematics teleoperation tissue_model ui_accessible_label
  ui_calibration ui_demo ui_diagnostics ui_force_plot ui_gl_calibration ui_gl_console
  ui_gl_diagnostics ui_gl_main_window ui_gl_recording ui_gl_replay ui_gl_report_snapshot
  ui_gl_views ui_gl_watchdog ui_panels ui_replay ui_report ui_targeting_view virtual_bus
  cli_image cli_plan imaging_registration imaging_volume phantom_image planning ui_slice_view
  igtl_codec igtl_console igtl_feed igtl_plan_review igtl_server cli_igtl)
# libopenigtlink 1.11 (Debian's libopenigtlink-dev): the reference the igtl_* tests check the
# project's own codec against. Its config file defines variables only; one interface target here.
find_package(OpenIGTLink REQUIRED NO_MODULE)
find_library(NEEDLESTEER_OPENIGTLINK_LIBRARY OpenIGTLink HINTS ${OpenIGTLink_LIBRARY_DIRS} REQUIRED)
add_library(needlesteer_test_openigtlink INTERFACE)
target_include_directories(needlesteer_test_openigtlink SYSTEM INTERFACE ${OpenIGTLink_INCLUDE_DIRS})
target_link_libraries(needlesteer_test_openigtlink INTERFACE ${NEEDLESTEER_OPENIGTLINK_LIBRARY})
# Shared helpers, compiled once for every test executable.
add_library(needlesteer_test_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp)
target_include_directories(needlesteer_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(needlesteer_test_support PUBLIC needlesteer_hardware Qt6::Test PRIVATE needlesteer_warnings)
target_compile_definitions(needlesteer_test_support PUBLIC
  NEEDLESTEER_CLI="$<TARGET_FILE:needlesteer>"
  NEEDLESTEER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The headers every test file parses (QtTest's umbrella header alone is about 60 % of a test
# file's compile time with GCC 12), precompiled once per set of linked libraries: the test targets
# that link the same libraries have the same compile definitions, so they share one precompiled
# header (REUSE_FROM its first target; a mismatch is an error, -Winvalid-pch with -Werror, or
# clang's own check, never a silent slow build). System headers only: a test file still has to
# include what it uses.
set(NEEDLESTEER_TEST_PCH <QtTest> <Eigen/Core> <nlohmann/json.hpp> <filesystem> <fstream> <sstream>
  <string> <vector>)
# The cases of the suites left out of CI's asan step that run there all the same (<area>_sanitized,
# below): option and input refusals, a whole insertion scenario (simulated time), faults before the
# operator engages, the outputs-never-destroy-inputs checks, the rig commands without a second
# process. Left out: whole scenarios paced by the clock or served over OpenIGTLink, two-process rigs.
set(NEEDLESTEER_SANITIZED_CASES_cli_scenario insertionReproducesFig14 badOptionsAreRefused
  faultBeforeEngageEndsTheRun outputsNeverDestroyInputs malformedOptionsAreRefusedByName)
set(NEEDLESTEER_SANITIZED_CASES_cli_igtl optionsRefused)
set(NEEDLESTEER_SANITIZED_CASES_cli_rig rigCheckWithoutARig inProcessRigSim operatorScriptMustBeARegularFile
  usageErrors)
foreach(area IN LISTS TEST_AREAS)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/tst_${area}.cpp)
  if((area MATCHES "^ui_" OR area STREQUAL "igtl_plan_review") AND NOT NEEDLESTEER_BUILD_UI)
    continue()
  endif()
  add_executable(test_${area} ${src})
  target_link_libraries(test_${area} PRIVATE needlesteer_test_support needlesteer_warnings)
  # GCC 12's -Warray-bounds false positive in std::string's inlined copy (literal + string
  # chains; googletest and google/benchmark hit it too: google/googletest#4108,
  # google/benchmark#1398) came and went in the test files with unrelated header changes. Off for
  # the tests only; the libraries keep it, and the ASan suite checks bounds at run time. Its twin,
  # -Wstringop-overflow ("writing 25 bytes into a region of size 16" in char_traits.h's memcpy of
  # a string literal, GCC bug 105329), appeared in tst_canopen_boot.cpp with the precompiled
  # headers' include order, and -Wstringop-overread ("reading 230 bytes from a region of size 16",
  # literal + string in tst_session_hostile.cpp): off for the tests too.
  target_compile_options(test_${area} PRIVATE
    "$<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-array-bounds;-Wno-stringop-overflow;-Wno-stringop-overread>")
  # The sanitizer builds (CI's asan and tsan steps) compile the test files themselves at -O0: the
  # libraries under test keep their preset's optimisation (what runs is the product's code), and
  # the test files, most of the build, take about half the CPU time (tst_config_hostile.cpp with
  # clang 14, ASan+UBSan: 25 s at -O1 -g, 13 s at -O0).
  if(NEEDLESTEER_SANITIZE)
    target_compile_options(test_${area} PRIVATE -O0)
  endif()
  target_compile_definitions(test_${area} PRIVATE
    NEEDLESTEER_CLI="$<TARGET_FILE:needlesteer>"
    NEEDLESTEER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set(label unit)
  if(area MATCHES "^ui_")
    target_link_libraries(test_${area} PRIVATE needlesteer_console_window)
    set(label ui)
  elseif(area MATCHES "^app_")
    target_link_libraries(test_${area} PRIVATE needlesteer_app)
  elseif(area MATCHES "^cli")
    add_dependencies(test_${area} needlesteer)
    set(label cli)
  endif()
  if(area MATCHES "^report_")
    target_link_libraries(test_${area} PRIVATE needlesteer_report) # ui/report alone: Qt Gui, no widgets
  elseif(area STREQUAL "scenario")
    target_link_libraries(test_${area} PRIVATE needlesteer_scenario) # app/scenario: label unit
  elseif(area STREQUAL "cli_io")
    target_link_libraries(test_${area} PRIVATE needlesteer_cli_io) # app/cli's option and number layer
  endif()
  if(area MATCHES "^igtl_" OR area STREQUAL "cli_igtl")
    target_link_libraries(test_${area} PRIVATE needlesteer_igtl_feed needlesteer_test_openigtlink)
  endif()
  if(area STREQUAL "igtl_console")
    target_link_libraries(test_${area} PRIVATE needlesteer_app) # the console's options and stack, no widgets
  endif()
  if(area STREQUAL "igtl_plan_review")
    # The plan review panel (plain widgets, offscreen) wired as the console wires it; no 3D view.
    target_link_libraries(test_${area} PRIVATE needlesteer_console_window)
    add_dependencies(test_${area} needlesteer) # `needlesteer session info` on the recorded session
  endif()
  if(area STREQUAL "guidance")
    target_link_libraries(test_${area} PRIVATE needlesteer_app) # app/console/guidance: plain maths, label unit
  endif()
  if(area STREQUAL "ui_gl_diagnostics")
    add_dependencies(test_${area} needlesteer) # starts `needlesteer rig-sim` as the rig
  endif()
  if(area STREQUAL "ui_slice_view")
    add_dependencies(test_${area} needlesteer) # `needlesteer session info` on the image plan's session
  endif()
  if(area MATCHES "^ui_gl_" OR area STREQUAL "ui_slice_view")
    # QOpenGLWidget and Debian's GLX-only VTK need a real X display: run under Xvfb with xcb
    # (design/QT_VTK.md). ui_slice_view's image views are VTK views too.
    add_test(NAME ${area}
      COMMAND xvfb-run -a -s "-screen 0 1280x800x24" $<TARGET_FILE:test_${area}>)
    set(gl_env "QT_QPA_PLATFORM=xcb")
    if(NEEDLESTEER_SANITIZE MATCHES "address")
      if(NOT TARGET needlesteer_test_no_dlclose)
        add_library(needlesteer_test_no_dlclose SHARED ${CMAKE_CURRENT_SOURCE_DIR}/support/no_dlclose.c)
        # Preloaded into xvfb-run's shell and Xvfb too: must not itself need the sanitizer runtime.
        target_compile_options(needlesteer_test_no_dlclose PRIVATE -fno-sanitize=all)
        target_link_options(needlesteer_test_no_dlclose PRIVATE -fno-sanitize=all)
      endif()
      add_dependencies(test_${area} needlesteer_test_no_dlclose)
      list(APPEND gl_env
        "LD_PRELOAD=$<TARGET_FILE:needlesteer_test_no_dlclose>"
        "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:verify_asan_link_order=0"
        "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_gl.supp")
    endif()
    set_tests_properties(${area} PROPERTIES LABELS "ui;gl" TIMEOUT 300 ENVIRONMENT "${gl_env}")
  else()
    add_test(NAME ${area} COMMAND test_${area})
    set_tests_properties(${area} PROPERTIES LABELS ${label} TIMEOUT 300
      ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
  endif()
  # Under ASan+UBSan the whole of cli_scenario, cli_igtl and cli_rig is left out of CI's asan step
  # (scripts/sanitize.sh: whole scenarios past the time limit, real-time processes late); their
  # cases that are neither slow nor paced by the clock run there as <area>_sanitized.
  if(NEEDLESTEER_SANITIZE MATCHES "address" AND DEFINED NEEDLESTEER_SANITIZED_CASES_${area})
    add_test(NAME ${area}_sanitized COMMAND test_${area} ${NEEDLESTEER_SANITIZED_CASES_${area}})
    set_tests_properties(${area}_sanitized PROPERTIES LABELS ${label} TIMEOUT 600
      ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
  endif()
  get_target_property(pch_libs test_${area} LINK_LIBRARIES)
  string(MD5 pch_key "${pch_libs}")
  if(DEFINED NEEDLESTEER_PCH_OWNER_${pch_key})
    target_precompile_headers(test_${area} REUSE_FROM ${NEEDLESTEER_PCH_OWNER_${pch_key}})
  else()
    target_precompile_headers(test_${area} PRIVATE ${NEEDLESTEER_TEST_PCH})
    set(NEEDLESTEER_PCH_OWNER_${pch_key} test_${area})
  endif()
  # AUTOMOC's mocs_compilation.cpp holds nothing here (each test includes its own .moc), yet with
  # the precompiled header GCC spent ~3 s loading it per test: ~135 s of a 2-core build.
  set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/test_${area}_autogen/mocs_compilation.cpp
    TARGET_DIRECTORY test_${area} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endforeach()

# The command-line tool links no VTK (and no widgets or X11 of its own); the check itself fails on
# the console, which does.
add_test(NAME cli_links_no_vtk
  COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:needlesteer> -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_no_vtk.cmake)
set_tests_properties(cli_links_no_vtk PROPERTIES LABELS cli)
if(NEEDLESTEER_BUILD_UI)
  add_test(NAME cli_links_no_vtk_detects
    COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:needlesteer-console>
            -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_no_vtk.cmake)
  # Passes only on the check's own finding (not on a missing file or a failed ldd).
  set_tests_properties(cli_links_no_vtk_detects PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "check_no_vtk: found [1-9][0-9]* VTK libraries")
endif()

# No function outside tests/ longer than 80 lines (issue 11's rule; universal-ctags' end lines).
add_test(NAME function_length COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/function-length.sh 80)
set_tests_properties(function_length PROPERTIES LABELS unit TIMEOUT 60)

# The dependency rule (cmake/Layering.cmake) refuses a violating link at configure time: tiny
# projects with and without a violation are configured (no compiler needed).
add_test(NAME layering
  COMMAND ${CMAKE_COMMAND} -DLAYERING=${PROJECT_SOURCE_DIR}/cmake/Layering.cmake
          -DPROJECTS=${CMAKE_CURRENT_SOURCE_DIR}/layering -DWORK=${CMAKE_CURRENT_BINARY_DIR}/layering
          -DGENERATOR=${CMAKE_GENERATOR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.cmake)
set_tests_properties(layering PROPERTIES LABELS unit TIMEOUT 120)

if(NEEDLESTEER_FUZZ)
  add_subdirectory(fuzz)
endif()

# Real SocketCAN tests inside a QEMU VM with vcan (label: vm). See tests/vm/README.md.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vm/CMakeLists.txt)
  add_subdirectory(vm)
endif()

if(NEEDLESTEER_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  set(BENCHMARKS
    bench_can bench_master_fk bench_replay bench_rt bench_session bench_slave_kinematics
    bench_trace_session bench_virtual_bus)
  foreach(name IN LISTS BENCHMARKS)
    add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/bench/${name}.cpp)
    target_link_libraries(${name} PRIVATE needlesteer_hardware benchmark::benchmark needlesteer_warnings)
    if(name STREQUAL "bench_master_fk")
      target_link_libraries(${name} PRIVATE needlesteer_cli_io) # the master-fk command's per-line function
    endif()
    target_compile_definitions(${name} PRIVATE NEEDLESTEER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()

# The person-driven suite (label: person): the real console under Xvfb, found through the AT-SPI
# accessibility tree and driven with X input events (xdotool). See tests/person/README.md.
if(NEEDLESTEER_BUILD_UI AND EXISTS /usr/bin/python3)
  # The layout case once per screen size, each with a desktop (and AT-SPI bus) of its own.
  foreach(case procedure estop clutch unreachable images navigation layout:1024x640 layout:1920x1080)
    string(REPLACE ":" ";" parts ${case})
    list(GET parts 0 name)
    set(size_args)
    set(test_name person_${name})
    if(case MATCHES ":")
      list(GET parts 1 size)
      set(size_args --size ${size})
      set(test_name person_${name}_${size})
    endif()
    add_test(NAME ${test_name}
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/person/run.py
              --console $<TARGET_FILE:needlesteer-console> --case ${name} ${size_args}
              --artifacts ${CMAKE_CURRENT_BINARY_DIR}/person-failures/${test_name} --timeout 280)
    # One at a time: each runs a console with two software-rendered 3D views; two at once on a
    # 2-core machine make every AT-SPI round trip (answered between two frames) twice as slow.
    set_tests_properties(${test_name} PROPERTIES LABELS "person;ui" TIMEOUT 300 RESOURCE_LOCK person_desktop)
  endforeach()
endif()

# The core, split into targets by what they may depend on (core/README.md). No Qt, no VTK.
#   needlesteer_text        locale-independent number text (standard library only)
#   needlesteer_kinematics  master and slave kinematics and geometry (links Eigen only)
#   needlesteer_control     control cycle, real-time loop, safety supervisor, procedure, rig
#                           interface types, the loop's sample/event types, the breach monitor
#                           and its segment geometry (core/planning; links no SQLite,
#                           zlib or JSON library; its objects contain no JSON code)
#   needlesteer_config      the rig configuration read from JSON (nlohmann_json)
#   needlesteer_session     recording, reading and replaying sessions (SQLite, zlib)
#   needlesteer_imaging     image volumes (NRRD, MetaImage, DICOM through GDCM), registration,
#                           bead detection (Eigen, zlib, GDCM's C++ library; no Qt, no VTK)
#   needlesteer_planning    the plan check, the vessel and target found in the image (control, imaging)
#   needlesteer_core        INTERFACE: all of the above, for hardware/, app/, ui/ and tests/
# Each is tagged with its layer (cmake/Layering.cmake): a lower one cannot link a higher one.
if(NEEDLESTEER_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link) # coverage for libFuzzer (top-level CMakeLists.txt)
endif()

add_library(needlesteer_text STATIC
  text/number_text.cpp
  text/output_path.cpp)
needlesteer_layer(needlesteer_text LAYER core.text)

add_library(needlesteer_kinematics STATIC
  kinematics/master_geometry.cpp
  kinematics/master_kinematics.cpp
  kinematics/slave_geometry.cpp
  kinematics/slave_kinematics.cpp)
target_link_libraries(needlesteer_kinematics PUBLIC Eigen3::Eigen)
needlesteer_layer(needlesteer_kinematics LAYER core.kinematics)
if(NEEDLESTEER_FUZZ)
  # The Newton solves are numerics, not a decoder: coverage counters stay, but no comparison
  # tracing (libFuzzer's trace-cmp callbacks in the solver loop took 35 % of fuzz_batch_lines).
  target_compile_options(needlesteer_kinematics PRIVATE -fno-sanitize-coverage=trace-cmp)
endif()

add_library(needlesteer_control STATIC
  control/control_cycle.cpp
  control/force_path.cpp
  control/master_haptics.cpp
  control/teleoperation.cpp
  planning/breach_monitor.cpp
  planning/segment_geometry.cpp
  procedure/force_controlled_insertion.cpp
  procedure/procedure.cpp
  procedure/puncture_detector.cpp
  rig/rig_types.cpp
  rt/bare_timer_loop.cpp
  rt/control_loop.cpp
  rt/latency_histogram.cpp
  rt/loop_stats.cpp
  rt/periodic_thread.cpp
  rt/rt_thread_setup.cpp
  safety/frozen_encoder.cpp
  safety/encoder_probe.cpp
  safety/supervisor.cpp
  session/session_types.cpp)
target_link_libraries(needlesteer_control PUBLIC needlesteer_kinematics Threads::Threads)
needlesteer_layer(needlesteer_control LAYER core.control)

add_library(needlesteer_config STATIC
  config/config_file.cpp
  config/config_paths.cpp
  config/config_schema.cpp
  config/config_secrets.cpp
  config/control_config.cpp
  config/control_cycle_json.cpp
  config/engineer_config.cpp
  config/geometry_json.cpp
  config/json_reader.cpp
  config/pin_hash.cpp
  config/short_text.cpp)
target_link_libraries(needlesteer_config PUBLIC needlesteer_control needlesteer_text nlohmann_json::nlohmann_json)
target_compile_definitions(needlesteer_config PUBLIC
  NEEDLESTEER_RESOURCE_DIR="${PROJECT_SOURCE_DIR}/resources")
needlesteer_layer(needlesteer_config LAYER core.config)

add_library(needlesteer_session STATIC
  session/recorder.cpp
  session/replay_cursor.cpp
  session/sample_codec.cpp
  session/session_reader.cpp
  session/session_notes.cpp
  session/session_schema.cpp
  session/session_summary.cpp
  session/sqlite_db.cpp
  session/synthetic_session.cpp)
target_link_libraries(needlesteer_session PUBLIC needlesteer_config needlesteer_text SQLite::SQLite3 ZLIB::ZLIB)
needlesteer_layer(needlesteer_session LAYER core.session)

# GDCM's C++ libraries only: its VTK classes are another package (and the CLI links no VTK).
set(GDCM_SKIP_USE_VTK ON)
find_package(GDCM REQUIRED)
add_library(needlesteer_imaging STATIC
  imaging/bead_detector.cpp
  imaging/dicom_series.cpp
  imaging/header_text.cpp
  imaging/metaimage_io.cpp
  imaging/nrrd_io.cpp
  imaging/point_file.cpp
  imaging/registration.cpp
  imaging/volume.cpp
  imaging/volume_io.cpp
  imaging/voxel_data.cpp)
target_link_libraries(needlesteer_imaging PUBLIC needlesteer_text Eigen3::Eigen PRIVATE ZLIB::ZLIB gdcmMSFF)
target_include_directories(needlesteer_imaging SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
needlesteer_layer(needlesteer_imaging LAYER core.imaging)

# The plan on the image: the plan check against the slave's workspace and a critical structure,
# the vessel and the target found in the image (kinematics, the procedure's reach, imaging).
# (The segment geometry and the breach monitor are the control cycle's: they are in needlesteer_control.)
add_library(needlesteer_planning STATIC
  planning/image_structures.cpp
  planning/plan_check.cpp)
target_link_libraries(needlesteer_planning PUBLIC needlesteer_control needlesteer_imaging needlesteer_text)
needlesteer_layer(needlesteer_planning LAYER core.planning)

set(NEEDLESTEER_CORE_TARGETS
  needlesteer_text needlesteer_kinematics needlesteer_control needlesteer_config needlesteer_session
  needlesteer_imaging needlesteer_planning)
foreach(target IN LISTS NEEDLESTEER_CORE_TARGETS)
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE needlesteer_warnings)
  target_compile_definitions(${target} PUBLIC NEEDLESTEER_VERSION="${PROJECT_VERSION}")
endforeach()

add_library(needlesteer_core INTERFACE)
target_link_libraries(needlesteer_core INTERFACE ${NEEDLESTEER_CORE_TARGETS})
needlesteer_layer(needlesteer_core LAYER core)

# Sanitizer builds are Debug (-O0): the kinematics' fixed-size Eigen code then runs ~50x slower,
# too slow for the simulated rig to answer the console in time in the two-process CLI tests.
# -O1 (AddressSanitizer's recommended level) keeps every check and the debug info.
if(NEEDLESTEER_SANITIZE)
  get_target_property(KINEMATICS_SOURCES needlesteer_kinematics SOURCES)
  set_source_files_properties(${KINEMATICS_SOURCES} PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O1>")
endif()

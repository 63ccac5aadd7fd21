# needlesteer_hardware: CAN transports, the CANopen subset, the rig over CANopen, the simulated rig.
# Explicit source lists: a new file is added here (hardware/README.md).
if(NEEDLESTEER_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link) # coverage for libFuzzer (top-level CMakeLists.txt)
endif()
set(NEEDLESTEER_SIM_SOURCES
  sim/cia402_device.cpp
  sim/object_dictionary.cpp
  sim/operator_script.cpp
  sim/phantom_features.cpp
  sim/phantom_image.cpp
  sim/sim_cst_drive.cpp
  sim/sim_drive.cpp
  sim/sim_force_sensor.cpp
  sim/sim_master.cpp
  sim/sim_node.cpp
  sim/sim_rig.cpp
  sim/sim_stack.cpp
  sim/tissue_model.cpp
)
add_library(needlesteer_hardware STATIC
  can/bus_load.cpp
  can/can_config.cpp
  can/can_error.cpp
  can/candump_log.cpp
  can/loopback_transport.cpp
  can/monitor_transport.cpp
  can/socketcan_transport.cpp
  can/trace_replay.cpp
  can/tracing_transport.cpp
  can/transport.cpp
  can/virtual_bus.cpp
  canopen/boot_sequence.cpp
  canopen/canopen_codec.cpp
  canopen/canopen_manager.cpp
  canopen/cia402_drive.cpp
  canopen/emcy.cpp
  canopen/heartbeat.cpp
  canopen/sdo_client.cpp
  rig/canopen_rig.cpp
  rig/frame_decoder.cpp
  rig/rig_config.cpp
  rig/rig_layout.cpp
  rig/rig_stack.cpp
  rig/trace_session.cpp
  ${NEEDLESTEER_SIM_SOURCES})
target_link_libraries(needlesteer_hardware PUBLIC needlesteer_core PRIVATE needlesteer_warnings)
needlesteer_layer(needlesteer_hardware LAYER hardware)
# Sanitizer builds are Debug (-O0): the simulated rig's physics (fixed-size Eigen, many substeps)
# would fall behind real time; see core/CMakeLists.txt.
if(NEEDLESTEER_SANITIZE)
  set_source_files_properties(${NEEDLESTEER_SIM_SOURCES} PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O1>")
endif()

# needlesteer_igtl: the OpenIGTLink codec and stream framer (hardware/igtl/README.md); the standard
# library only (libopenigtlink is what its tests check it against, not what it is built on).
add_library(needlesteer_igtl STATIC
  igtl/igtl_codec.cpp
  igtl/igtl_framer.cpp
  igtl/igtl_server.cpp)
target_link_libraries(needlesteer_igtl PUBLIC needlesteer_text Threads::Threads PRIVATE needlesteer_warnings)
needlesteer_layer(needlesteer_igtl LAYER hardware)
# needlesteer_igtl_feed: the messages the console sends, made from the loop's snapshot.
add_library(needlesteer_igtl_feed STATIC igtl/igtl_feed.cpp)
target_link_libraries(needlesteer_igtl_feed PUBLIC needlesteer_igtl needlesteer_core PRIVATE needlesteer_warnings)
needlesteer_layer(needlesteer_igtl_feed LAYER hardware)

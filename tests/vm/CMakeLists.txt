# Real SocketCAN tests: statically linked programs run inside QEMU (Debian's kernel, vcan).
# See README.md. Every program declared with needlesteer_vm_program() is copied into the
# initramfs' /tests folder, whose executables the VM's init runs one after the other.

# The CAN transport sources the VM programs need (no Qt, no SQLite: they link statically).
set(VM_CAN_SOURCES
  ${PROJECT_SOURCE_DIR}/hardware/can/transport.cpp
  ${PROJECT_SOURCE_DIR}/hardware/can/can_error.cpp
  ${PROJECT_SOURCE_DIR}/hardware/can/socketcan_transport.cpp
  ${PROJECT_SOURCE_DIR}/hardware/can/loopback_transport.cpp
  ${PROJECT_SOURCE_DIR}/hardware/can/candump_log.cpp
  ${PROJECT_SOURCE_DIR}/hardware/can/tracing_transport.cpp
  ${PROJECT_SOURCE_DIR}/hardware/can/trace_replay.cpp
  ${PROJECT_SOURCE_DIR}/core/config/short_text.cpp)

set(NEEDLESTEER_VM_PROGRAMS)
# needlesteer_vm_program(NAME SOURCES...): a static executable that runs inside the VM.
# It must exit 0 on success; it finds vcan0 (FD), vcan1 (classic), vcan2 (down), /tmp, lo.
function(needlesteer_vm_program name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE needlesteer_warnings Threads::Threads)
  # Sanitizer runtimes do not link statically; the vm label is excluded in those presets.
  if(NOT NEEDLESTEER_SANITIZE)
    target_link_options(${name} PRIVATE -static)
  endif()
  set(NEEDLESTEER_VM_PROGRAMS ${NEEDLESTEER_VM_PROGRAMS} ${name} PARENT_SCOPE)
endfunction()

needlesteer_vm_program(vcan_test vcan_test.cpp ${VM_CAN_SOURCES})
# The console's CANopen boot against the simulated rig in a second process (fork) on vcan0/vcan3.
# The whole hardware and core libraries link statically (SQLite and zlib have static archives).
file(READ ${PROJECT_SOURCE_DIR}/resources/config/default-rig.json NEEDLESTEER_VM_CONFIG_TEXT)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/vm_default_config.hpp
  "#pragma once\n// Generated from resources/config/default-rig.json.\nstatic const char* const kDefaultRigConfig = R\"NSCFG(${NEEDLESTEER_VM_CONFIG_TEXT})NSCFG\";\n")
needlesteer_vm_program(canopen_boot_test canopen_boot_test.cpp)
target_include_directories(canopen_boot_test PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
# Link the project's archives by file with the static SQLite and zlib archives (the imported
# targets name the shared objects, which -static refuses).
find_library(NEEDLESTEER_SQLITE_STATIC NAMES libsqlite3.a REQUIRED)
find_library(NEEDLESTEER_Z_STATIC NAMES libz.a REQUIRED)
# The archives in link order, highest first (core/CMakeLists.txt).
set(VM_ARCHIVES needlesteer_hardware needlesteer_session needlesteer_config needlesteer_planning needlesteer_control
  needlesteer_kinematics needlesteer_text)
add_dependencies(canopen_boot_test ${VM_ARCHIVES})
list(TRANSFORM VM_ARCHIVES REPLACE "(.+)" "$<TARGET_FILE:\\1>" OUTPUT_VARIABLE VM_ARCHIVE_FILES)
target_link_libraries(canopen_boot_test PRIVATE
  ${VM_ARCHIVE_FILES}
  ${NEEDLESTEER_SQLITE_STATIC} ${NEEDLESTEER_Z_STATIC} Eigen3::Eigen nlohmann_json::nlohmann_json dl)
target_compile_definitions(canopen_boot_test PRIVATE NEEDLESTEER_VERSION="${PROJECT_VERSION}"
  NEEDLESTEER_RESOURCE_DIR="/")

set(vm_test_args)
foreach(p IN LISTS NEEDLESTEER_VM_PROGRAMS)
  list(APPEND vm_test_args --test $<TARGET_FILE:${p}>)
endforeach()
add_test(NAME socketcan_vm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vm_test.sh --work-dir ${CMAKE_BINARY_DIR}/vm ${vm_test_args})
set_tests_properties(socketcan_vm PROPERTIES LABELS vm TIMEOUT 600)

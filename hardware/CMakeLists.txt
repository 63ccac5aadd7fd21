# needlesteer_hardware: CAN transports, the CANopen subset, the rig over CANopen, the simulated rig.
file(GLOB_RECURSE HW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(needlesteer_hardware STATIC ${HW_SOURCES})
target_link_libraries(needlesteer_hardware PUBLIC needlesteer_core PRIVATE needlesteer_warnings)
# Sanitizer builds are Debug (-O0): the simulated rig's physics (fixed-size Eigen, many substeps)
# would fall behind real time; see core/CMakeLists.txt.
if(NEEDLESTEER_SANITIZE)
  file(GLOB SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
  set_source_files_properties(${SIM_SOURCES} PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O1>")
endif()

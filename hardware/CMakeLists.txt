# needlesteer_hardware: CAN transports, the CANopen subset, the rig over CANopen, the simulated rig.
file(GLOB_RECURSE HW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(needlesteer_hardware STATIC ${HW_SOURCES})
target_link_libraries(needlesteer_hardware PUBLIC needlesteer_core PRIVATE needlesteer_warnings)

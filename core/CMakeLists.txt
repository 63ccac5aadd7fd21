# needlesteer_core: kinematics, control, safety, the real-time loop, procedure, sessions.
# No Qt, no VTK: Eigen, nlohmann_json (config edge only), SQLite and zlib (sessions), the standard library.
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(needlesteer_core STATIC ${CORE_SOURCES})
target_include_directories(needlesteer_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needlesteer_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads SQLite::SQLite3 ZLIB::ZLIB
  PRIVATE needlesteer_warnings)
target_compile_definitions(needlesteer_core PUBLIC
  NEEDLESTEER_VERSION="${PROJECT_VERSION}"
  NEEDLESTEER_RESOURCE_DIR="${PROJECT_SOURCE_DIR}/resources")
# Sanitizer builds are Debug (-O0): the kinematics' fixed-size Eigen code then runs ~50x slower,
# too slow for the simulated rig to answer the console in time in the two-process CLI tests.
# -O1 (AddressSanitizer's recommended level) keeps every check and the debug info.
if(NEEDLESTEER_SANITIZE)
  file(GLOB KINEMATICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/*.cpp)
  set_source_files_properties(${KINEMATICS_SOURCES} PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O1>")
endif()

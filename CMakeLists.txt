cmake_minimum_required(VERSION 3.25)
project(NeedleSteer VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The dependency rule: needlesteer_layer(<target> LAYER ...) per target, checked at the end.
include(cmake/Layering.cmake)

option(NEEDLESTEER_WERROR "Treat warnings as errors" OFF)
option(NEEDLESTEER_BUILD_UI "Build the Qt/VTK console" ON)
option(NEEDLESTEER_BUILD_BENCH "Build Google Benchmark programs" ON)
set(NEEDLESTEER_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address,undefined' or 'thread'")
option(NEEDLESTEER_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; the fuzz preset)" OFF)

add_library(needlesteer_warnings INTERFACE)
target_compile_options(needlesteer_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${NEEDLESTEER_WERROR}>:-Werror>)

if(NEEDLESTEER_SANITIZE)
  add_compile_options(-fsanitize=${NEEDLESTEER_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${NEEDLESTEER_SANITIZE})
endif()
# NEEDLESTEER_FUZZ: libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link) goes on what
# the fuzz targets run, core/, hardware/ and tests/fuzz/ (their CMakeLists.txt); the targets link
# -fsanitize=fuzzer. The CLI and the test executables of the same build (CI's asan step) are not
# instrumented: coverage feedback is of no use to them and costs build time.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Test)

enable_testing()

add_subdirectory(core)
add_subdirectory(hardware)
# ui/report (Qt Gui) always; the widgets and VTK scenes only with NEEDLESTEER_BUILD_UI.
add_subdirectory(ui)
add_subdirectory(app)
add_subdirectory(tests)
add_subdirectory(packaging)

# Fails the configure when a target links a higher layer (cmake/Layering.cmake).
needlesteer_check_layers()

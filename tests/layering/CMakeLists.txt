# A tiny project for tests/layering/check_layering.cmake: the real layer names, INTERFACE targets
# (no compiler needed), and one link chosen by CASE.
cmake_minimum_required(VERSION 3.25)
project(layering_case LANGUAGES NONE)
include(${LAYERING})

add_library(kinematics INTERFACE)
add_library(control INTERFACE)
add_library(hardware INTERFACE)
add_library(widgets INTERFACE)
add_library(console INTERFACE)
add_library(ns::widgets ALIAS widgets)
needlesteer_layer(kinematics LAYER core.kinematics)
needlesteer_layer(control LAYER core.control)
needlesteer_layer(hardware LAYER hardware)
needlesteer_layer(widgets LAYER ui)
needlesteer_layer(console LAYER app)
# The allowed direction, always present.
target_link_libraries(control INTERFACE kinematics)
target_link_libraries(hardware INTERFACE control)
target_link_libraries(widgets INTERFACE hardware)
target_link_libraries(console INTERFACE widgets)

if(CASE STREQUAL "hardware-links-ui")
  target_link_libraries(hardware INTERFACE ns::widgets) # through an alias
elseif(CASE STREQUAL "kinematics-links-control")
  target_link_libraries(kinematics INTERFACE $<LINK_ONLY:control>)
elseif(NOT CASE STREQUAL "allowed")
  message(FATAL_ERROR "unknown CASE '${CASE}'")
endif()

needlesteer_check_layers()

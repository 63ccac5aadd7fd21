# The dependency rule, written in CMake: app -> ui -> hardware -> core, and inside core
# session -> config -> planning -> control -> kinematics (text below them all; imaging links only text;
# planning links control and imaging). A target may link targets of
# its own layer or of a lower one, never of a higher one.
#
#   needlesteer_layer(<target> LAYER <layer>)   one line after each add_library/add_executable
#   needlesteer_check_layers()                  once, at the end of the top-level CMakeLists.txt
#
# The check walks every tagged target's LINK_LIBRARIES and INTERFACE_LINK_LIBRARIES and fails the
# configure with one line per violation, naming both targets and their layers. Untagged targets
# (tests, benchmarks, imported packages, needlesteer_warnings) are not checked.

# Lowest first.
set(NEEDLESTEER_LAYERS core.text core.imaging core.kinematics core.control core.planning core.config core.session
  core hardware ui app)

function(needlesteer_layer target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "LAYER" "")
  if(NOT TARGET ${target})
    message(FATAL_ERROR "needlesteer_layer: '${target}' is not a target")
  endif()
  list(FIND NEEDLESTEER_LAYERS "${arg_LAYER}" rank)
  if(rank EQUAL -1)
    string(REPLACE ";" ", " known "${NEEDLESTEER_LAYERS}")
    message(FATAL_ERROR "needlesteer_layer(${target}): unknown LAYER '${arg_LAYER}' (known: ${known})")
  endif()
  set_property(TARGET ${target} PROPERTY NEEDLESTEER_LAYER "${arg_LAYER}")
  set_property(GLOBAL APPEND PROPERTY NEEDLESTEER_LAYERED_TARGETS ${target})
endfunction()

# The layer of a link item, or "" when it is no tagged target ($<LINK_ONLY:x> and aliases resolved).
function(_needlesteer_layer_of item out_target out_layer)
  string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" item "${item}")
  set(${out_target} "${item}" PARENT_SCOPE)
  set(${out_layer} "" PARENT_SCOPE)
  if(item MATCHES "^\\$<" OR NOT TARGET "${item}")
    return()
  endif()
  get_target_property(aliased "${item}" ALIASED_TARGET)
  if(aliased)
    set(item "${aliased}")
  endif()
  get_target_property(layer "${item}" NEEDLESTEER_LAYER)
  if(layer)
    set(${out_target} "${item}" PARENT_SCOPE)
    set(${out_layer} "${layer}" PARENT_SCOPE)
  endif()
endfunction()

function(needlesteer_check_layers)
  get_property(targets GLOBAL PROPERTY NEEDLESTEER_LAYERED_TARGETS)
  set(violations "")
  foreach(target IN LISTS targets)
    get_target_property(layer ${target} NEEDLESTEER_LAYER)
    list(FIND NEEDLESTEER_LAYERS "${layer}" rank)
    set(items "")
    foreach(property LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(linked ${target} ${property})
      if(linked)
        list(APPEND items ${linked})
      endif()
    endforeach()
    list(REMOVE_DUPLICATES items)
    foreach(item IN LISTS items)
      _needlesteer_layer_of("${item}" dep dep_layer)
      if(dep_layer STREQUAL "")
        continue()
      endif()
      list(FIND NEEDLESTEER_LAYERS "${dep_layer}" dep_rank)
      if(dep_rank GREATER rank)
        string(APPEND violations "\n  ${target} (layer ${layer}) links ${dep} (layer ${dep_layer})")
      endif()
    endforeach()
  endforeach()
  if(violations)
    string(REPLACE ";" " -> " order "${NEEDLESTEER_LAYERS}")
    message(FATAL_ERROR "Layering violation: a target links a higher layer (order, lowest first: ${order}):"
                        "${violations}\nSee cmake/Layering.cmake and the layout in README.md.")
  endif()
endfunction()

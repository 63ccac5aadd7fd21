# cmake -DLAYERING=<cmake/Layering.cmake> -DPROJECTS=<this folder> -DWORK=<scratch> -DGENERATOR=<g>
#       -P check_layering.cmake
# Configures tests/layering/CMakeLists.txt once per case: the allowed links configure; a lower
# layer linking a higher one fails the configure with a message naming both targets.
function(configure_case name out_result out_output)
  file(REMOVE_RECURSE ${WORK}/${name})
  execute_process(
    COMMAND ${CMAKE_COMMAND} -S ${PROJECTS} -B ${WORK}/${name} -G ${GENERATOR}
            -DLAYERING=${LAYERING} -DCASE=${name}
    RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
  set(${out_result} ${result} PARENT_SCOPE)
  set(${out_output} "${output}" PARENT_SCOPE)
endfunction()

set(failures "")
configure_case(allowed result output)
if(NOT result EQUAL 0)
  string(APPEND failures "allowed links were refused:\n${output}\n")
endif()

foreach(case_expect IN ITEMS
    "hardware-links-ui|hardware \\(layer hardware\\) links widgets \\(layer ui\\)"
    "kinematics-links-control|kinematics \\(layer core.kinematics\\) links control \\(layer core.control\\)")
  string(REPLACE "|" ";" parts "${case_expect}")
  list(GET parts 0 name)
  list(GET parts 1 expected)
  configure_case(${name} result output)
  if(result EQUAL 0)
    string(APPEND failures "${name}: configured although it violates the layering\n")
  elseif(NOT output MATCHES "Layering violation" OR NOT output MATCHES "${expected}")
    string(APPEND failures "${name}: failed without naming both targets (expected /${expected}/):\n${output}\n")
  endif()
endforeach()

if(failures)
  message(FATAL_ERROR "${failures}")
endif()
message(STATUS "layering: allowed links configure; hardware->ui and kinematics->control are refused")

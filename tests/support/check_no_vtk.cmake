# cmake -DBINARY=<executable> -P check_no_vtk.cmake: fails when the executable loads any VTK
# library (ldd: also what its libraries pull in), or itself names Qt Widgets, Qt OpenGL or X11 as
# a needed library (readelf -d: its own NEEDED entries; Qt Gui may bring X11 in on its own).
# Test cli_links_no_vtk runs it on `needlesteer`; cli_links_no_vtk_detects on the console (it must
# find VTK there).
if(NOT BINARY OR NOT EXISTS "${BINARY}")
  message(FATAL_ERROR "check_no_vtk: no executable at '${BINARY}'")
endif()
execute_process(COMMAND ldd "${BINARY}" OUTPUT_VARIABLE ldd_out RESULT_VARIABLE ldd_rc)
if(NOT ldd_rc EQUAL 0 OR ldd_out STREQUAL "")
  message(FATAL_ERROR "check_no_vtk: ldd ${BINARY} failed (${ldd_rc})")
endif()
string(TOLOWER "${ldd_out}" ldd_lower)
string(REGEX MATCHALL "[^\n]*vtk[^\n]*" vtk_lines "${ldd_lower}")
if(vtk_lines)
  list(LENGTH vtk_lines n)
  list(GET vtk_lines 0 first)
  string(STRIP "${first}" first)
  # One unwrapped line (FATAL_ERROR text is wrapped): cli_links_no_vtk_detects matches it.
  message(STATUS "check_no_vtk: found ${n} VTK libraries in ${BINARY}, e.g. ${first}")
  message(FATAL_ERROR "check_no_vtk: ${BINARY} loads VTK")
endif()
execute_process(COMMAND readelf -d "${BINARY}" OUTPUT_VARIABLE elf_out RESULT_VARIABLE elf_rc)
if(NOT elf_rc EQUAL 0)
  message(FATAL_ERROR "check_no_vtk: readelf -d ${BINARY} failed (${elf_rc})")
endif()
string(REGEX MATCHALL "\\(NEEDED\\)[^\n]*\\[(libQt6Widgets|libQt6OpenGL|libX11)[^]]*\\]" needed "${elf_out}")
if(needed)
  message(FATAL_ERROR "check_no_vtk: ${BINARY} links directly: ${needed}")
endif()
string(REGEX MATCHALL "\\(NEEDED\\)" all_needed "${elf_out}")
list(LENGTH all_needed n_needed)
message(STATUS "check_no_vtk: ${BINARY}: no VTK among its libraries, ${n_needed} NEEDED entries, no widgets/X11 of its own")

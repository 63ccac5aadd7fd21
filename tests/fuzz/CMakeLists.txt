# libFuzzer targets (the `fuzz` preset: clang-14, ASan + UBSan, -fsanitize=fuzzer-no-link on
# core/, hardware/ and these files). scripts/fuzz.sh builds and runs them from tests/fuzz/corpus/<target>/.
if(NEEDLESTEER_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link) # coverage for libFuzzer (top-level CMakeLists.txt)
endif()
set(FUZZ_TARGETS fuzz_candump fuzz_canopen fuzz_config fuzz_sample_codec fuzz_session_file fuzz_trace_session
  fuzz_image_header fuzz_igtl fuzz_batch_lines)
foreach(name IN LISTS FUZZ_TARGETS)
  add_executable(${name} ${name}.cpp)
  if(name STREQUAL "fuzz_igtl")
    target_link_libraries(${name} PRIVATE needlesteer_igtl) # the codec alone (standard library only)
  elseif(name STREQUAL "fuzz_batch_lines")
    target_link_libraries(${name} PRIVATE needlesteer_cli_io) # app/cli's number and line layer
  else()
    target_link_libraries(${name} PRIVATE needlesteer_hardware)
  endif()
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE NEEDLESTEER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
add_custom_target(fuzz_all DEPENDS ${FUZZ_TARGETS})

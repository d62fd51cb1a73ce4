# libFuzzer targets (RAD_BUILD_FUZZERS, clang): the OBJ+MTL reader, the JSON scene reader
# and the kernel-spec parser. Each runs as a ctest (label fuzz) for RAD_FUZZ_SECONDS from
# its seed corpus in corpus/<target>/; the corpus it grows stays in the build folder and a
# crashing input is left in <build>/fuzz-artifacts/. Every crash found becomes a case in
# tests/test_bad_inputs.cpp.
set(RAD_FUZZ_SECONDS 60 CACHE STRING "Seconds each fuzz target runs in ctest")
set(RAD_FUZZ_ARTIFACTS ${CMAKE_BINARY_DIR}/fuzz-artifacts)
foreach(target obj json spec)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE rad_kernels)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${target})
  add_test(NAME fuzz.${target}
    COMMAND ${CMAKE_COMMAND} -E env TMPDIR=${CMAKE_CURRENT_BINARY_DIR}
            $<TARGET_FILE:fuzz_${target}> -max_total_time=${RAD_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
            -max_len=4096 -print_final_stats=1 -artifact_prefix=${RAD_FUZZ_ARTIFACTS}/${target}-
            ${corpus} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz TIMEOUT 600
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  file(MAKE_DIRECTORY ${corpus} ${RAD_FUZZ_ARTIFACTS})
endforeach()

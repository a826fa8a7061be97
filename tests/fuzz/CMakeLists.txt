# CI's short fuzzing pass (label `fuzz`; docs/reliability.md#fuzzing): scripts/fuzz.sh configures
# and builds the `fuzz` preset in its own tree (build-fuzz/: clang 14, ASan+UBSan, libFuzzer) and
# runs every target for MVPD_FUZZ_CI_SECONDS on its seeds and corpus. A crash, leak, timeout or
# out-of-memory input, or a fuzzer that fails to run, fails the test (the input is kept in
# build-fuzz/artifacts/). Only in an ordinary build with clang 14 installed; serial, because the
# fuzz build takes both cores. Exclude it while iterating: `scripts/test.sh -LE fuzz`.
find_program(MVPD_CLANGXX_14 clang++-14)
if(MVPD_CLANGXX_14 AND NOT MVPD_FUZZ AND NOT MVPD_SANITIZE)
  set(MVPD_FUZZ_CI_SECONDS 10 CACHE STRING "Seconds per fuzz target in the `fuzz` ctest pass")
  add_test(NAME fuzz.ShortPass
    COMMAND env MVPD_BUILD_DIR=${PROJECT_BINARY_DIR} MVPD_FUZZ_NICE=0
            ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --seconds ${MVPD_FUZZ_CI_SECONDS})
  # The cold fuzz build dominates (see docs/reliability.md for the measured time).
  set_tests_properties(fuzz.ShortPass PROPERTIES LABELS fuzz TIMEOUT 3600 RUN_SERIAL TRUE)
endif()

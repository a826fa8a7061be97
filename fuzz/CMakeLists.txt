# libFuzzer targets for every parser of outside input (docs/reliability.md#fuzzing). Built only by
# the `fuzz` preset (clang, MVPD_FUZZ=ON, ASan+UBSan): every library is compiled with
# -fsanitize=fuzzer-no-link (coverage), the targets link libFuzzer's main. scripts/fuzz.sh runs them.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "MVPD_FUZZ needs clang (libFuzzer): use `cmake --preset fuzz`")
endif()

add_custom_target(fuzz_all)
function(mvpd_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all ${name})
endfunction()

mvpd_fuzz_target(fuzz_rig_yaml mvpd::config)
mvpd_fuzz_target(fuzz_calibration mvpd::calibration)
mvpd_fuzz_target(fuzz_eval_input mvpd::evaluation)
mvpd_fuzz_target(fuzz_model_config mvpd::inference_model)
mvpd_fuzz_target(fuzz_checkpoint_index mvpd::inference_model)
if(TARGET mvpd::capture)
  mvpd_fuzz_target(fuzz_recording mvpd::capture)
endif()
if(TARGET mvpd::inference_core)
  mvpd_fuzz_target(fuzz_checkpoint mvpd::inference_core)
endif()
if(TARGET mvpd::transport)
  find_package(CycloneDDS REQUIRED)  # the idlc-generated types of the wire samples
  mvpd_fuzz_target(fuzz_dds_sample mvpd::transport)
  # from_wire() is module-private (transport/src) and works on the idlc-generated C types.
  target_include_directories(fuzz_dds_sample PRIVATE ${PROJECT_SOURCE_DIR}/transport/src
                             ${PROJECT_BINARY_DIR}/transport/idl)
  target_link_libraries(fuzz_dds_sample PRIVATE CycloneDDS::ddsc)
endif()

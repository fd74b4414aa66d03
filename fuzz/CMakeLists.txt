# libFuzzer targets (configured with -DOCPLAB_FUZZ=ON and clang; scripts/fuzz.sh
# builds and runs them).  The libraries are instrumented through ocplab_warnings.
foreach(target fuzz_scenario fuzz_qp_json)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_scenario PRIVATE ocplab_problems ocplab_warnings)
target_link_libraries(fuzz_qp_json PRIVATE ocplab_qp ocplab_warnings)

# Writes the seed QP dumps of fuzz/corpus/qp (fuzz_qp_seeds <dir>).
add_executable(fuzz_qp_seeds qp_seeds.cpp)
target_link_libraries(fuzz_qp_seeds PRIVATE ocplab_qp ocplab_warnings)

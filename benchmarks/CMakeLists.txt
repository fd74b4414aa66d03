# Google Benchmark binaries (Release builds); no timing anywhere else.
function(ocplab_add_benchmark name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark ocplab_warnings)
endfunction()

ocplab_add_benchmark(bench_model ocplab_problems)
ocplab_add_benchmark(bench_integrators ocplab_problems ocplab_integrators)
ocplab_add_benchmark(bench_plant ocplab_sim)
ocplab_add_benchmark(bench_ipopt ocplab_backends ocplab_problems)
ocplab_add_benchmark(bench_rti ocplab_backends ocplab_problems)
ocplab_add_benchmark(bench_altro ocplab_backends ocplab_problems)
ocplab_add_benchmark(bench_backends ocplab_backends ocplab_problems)

ocplab_add_benchmark(bench_closed_loop ocplab_control)
target_compile_definitions(bench_closed_loop PRIVATE OCPLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

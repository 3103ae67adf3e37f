find_package(benchmark REQUIRED)
add_executable(bench_sequence bench_sequence.cc)
target_compile_options(bench_sequence PRIVATE ${GUIDEPATH_WARNINGS})
target_link_libraries(bench_sequence PRIVATE guidepath_common benchmark::benchmark)

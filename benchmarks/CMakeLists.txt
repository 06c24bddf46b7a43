# stance_bench: Google Benchmark timings of the core algorithms on the 37-dof reference gait model
# (examples/reference_gait_model.hpp), in double and float. JSON output: --benchmark_format=json.
find_package(benchmark REQUIRED)

add_executable(stance_bench stance_bench.cpp)
target_link_libraries(stance_bench PRIVATE stance::stance benchmark::benchmark benchmark::benchmark_main)
target_include_directories(stance_bench PRIVATE ${PROJECT_SOURCE_DIR}/examples)
if(TARGET stance_dev_warnings)  # defined only when stance is the top-level project
  target_link_libraries(stance_bench PRIVATE stance_dev_warnings)
endif()

# stance_bench: Google Benchmark timings (JSON output: --benchmark_format=json).
#  - bench_core.cpp:    FK, CRBA, RNEA, ABA, Jacobians, contact rows and solves on the 37-dof reference
#                       gait model built in code (include/stance/samples/reference_gait_model.hpp), double and float;
#  - bench_iaa.cpp:     IAA on the real running trial loaded from data/ (BM_IaaFrame, BM_IaaFrameWithQdd,
#                       BM_IaaTrial, contributors and contacts scaling, the pieces of a frame);
#  - bench_muscles.cpp: BM_MuscleForces, the 92 native muscles of the running setup at one frame;
#  - bench_scaling.cpp: chains and trees of 10–200 bodies, float and autodiff, the GEMM flop limit;
#  - bench_simbody.cpp: BM_SimbodyIaaFrame, the OpenSim-style baseline, only when Simbody is found.
# Split into several translation units so that a change rebuilds only what it touches.
find_package(benchmark REQUIRED)

add_executable(stance_bench bench_core.cpp)
target_link_libraries(stance_bench PRIVATE stance::stance benchmark::benchmark benchmark::benchmark_main)
target_include_directories(stance_bench PRIVATE ${PROJECT_SOURCE_DIR}/examples ${CMAKE_CURRENT_SOURCE_DIR})
if(TARGET stance_dev_warnings)  # defined only when stance is the top-level project
  target_link_libraries(stance_bench PRIVATE stance_dev_warnings)
endif()

# The IAA benchmarks read the OpenSim files of data/ (pugixml).
if(TARGET stance_osim)
  target_sources(stance_bench PRIVATE running_trial.cpp bench_iaa.cpp bench_scaling.cpp bench_muscles.cpp)
  target_link_libraries(stance_bench PRIVATE stance::osim)
  target_compile_definitions(stance_bench PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

  find_package(Simbody QUIET)
  if(Simbody_FOUND)
    target_sources(stance_bench PRIVATE bench_simbody.cpp)
    target_include_directories(stance_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    # Simbody's headers are not warning-clean under -Wall -Wextra -Wpedantic.
    target_include_directories(stance_bench SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
    target_link_libraries(stance_bench PRIVATE ${Simbody_LIBRARIES})
    # Debian builds Simbody without NDEBUG, and SimTKcommon/internal/StateImpl.h changes class layouts
    # when NDEBUG is defined: the translation unit that includes Simbody must see it undefined.
    set_source_files_properties(bench_simbody.cpp PROPERTIES COMPILE_OPTIONS -UNDEBUG)
  else()
    message(STATUS "stance_bench: Simbody not found, BM_SimbodyIaaFrame is not built")
  endif()
else()
  message(STATUS "stance_bench: pugixml not found, the IAA benchmarks on the running trial are not built")
endif()

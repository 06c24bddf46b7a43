# The test files mirror the library: tests/<layer>/test_<header>.cpp for include/stance/<layer>/
# (spatial, model, algorithm, solver, contact, iaa, io, signal, muscle, trial), simbody/ for the
# cross-checks against Simbody, tools/ for the commands and the demo's findings, support/ for the
# shared fixtures (and their own test); test_allocation.cpp counts heap allocations across layers.
# Executables group the files by what they link (the readers, Simbody, the tools), not by folder.
find_package(Catch2 REQUIRED)
find_package(Threads REQUIRED)

# The tests check results, never timings: -O1 keeps them fast to run and halves the build time of the
# Release configuration's -O3 on CI's two cores (options given here come after the build type's).
add_compile_options(-O1)
# The spatial operations' forced inlining is a run-time optimization that costs compile time
# (common.hpp, STANCE_INLINE) and changes no result: the tests leave inlining to the compiler.
add_compile_definitions(STANCE_NO_FORCE_INLINE)
# Catch2's session, compiled once for every test executable (Catch2's header is heavy).
add_library(stance_test_main OBJECT main.cpp)
target_link_libraries(stance_test_main PRIVATE Catch2::Catch2 stance_dev_warnings)

# A test file's compile time is mostly the templates it instantiates, and the same instantiations
# recur across files: the solvers, ConstraintSystem and the engine in float and autodiff, the engine and the
# trial pipeline in double. Files that share them are compiled as one unity source per group
# (stance_unity_group), which instantiates them once: 1321 s of CPU for every object of CI's build
# before, about 900 s after (BENCHMARKS.md). OFF compiles every file on its own,
# which rebuilds less after an edit to one test file.
option(STANCE_UNITY_TESTS "Compile the test files that instantiate the same templates as one source per group" ON)
# stance_unity_group(<target> <group> <sources>...): <sources> of <target> compiled as one unity source.
function(stance_unity_group target group)
  if(CMAKE_VERSION VERSION_LESS 3.18)  # UNITY_BUILD_MODE GROUP
    return()
  endif()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ${STANCE_UNITY_TESTS} UNITY_BUILD_MODE GROUP)
  set_source_files_properties(${ARGN} PROPERTIES UNITY_GROUP ${group})
endfunction()

# ConstraintSystem's tests instantiate it in every scalar, as the engine's numerics tests do: they share
# their unity source (below) when the readers are built, and are part of stance_tests otherwise.
set(STANCE_CONSTRAINT_SYSTEM_TEST)
if(NOT TARGET stance::osim)
  set(STANCE_CONSTRAINT_SYSTEM_TEST contact/test_constraint_system.cpp)
endif()
add_executable(stance_tests $<TARGET_OBJECTS:stance_test_main>
  spatial/test_spatial.cpp
  model/test_coordinate_function.cpp
  model/test_joint.cpp
  algorithm/test_jacobian.cpp
  algorithm/test_dynamics.cpp
  model/test_model_errors.cpp
  solver/test_constrained_solver.cpp
  solver/test_dense_kernels.cpp
  solver/test_tree_cholesky.cpp
  ${STANCE_CONSTRAINT_SYSTEM_TEST}
  iaa/test_iaa_engine.cpp
  contact/test_contact_primitives.cpp
  contact/test_contact_activation.cpp
  contact/test_contact_physics.cpp
  contact/test_contact_registry.cpp
  contact/test_time_dependent.cpp
  support/test_support.cpp
  model/test_reference_gait_model.cpp)
target_link_libraries(stance_tests PRIVATE stance::stance Catch2::Catch2 stance_dev_warnings)
target_include_directories(stance_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
stance_unity_group(stance_tests model spatial/test_spatial.cpp model/test_coordinate_function.cpp model/test_joint.cpp
  algorithm/test_jacobian.cpp algorithm/test_dynamics.cpp model/test_model_errors.cpp model/test_reference_gait_model.cpp)
stance_unity_group(stance_tests solvers solver/test_constrained_solver.cpp solver/test_dense_kernels.cpp
  solver/test_tree_cholesky.cpp)
# The contact files (primitives, activation, physics, the engine) instantiate different things: as one
# unity source they took 75-108 s against 93-99 s apart, no measured gain, so they stay apart.
add_test(NAME stance_tests COMMAND stance_tests)

# scripts/sanitize's CI subset: the solver tests of stance_tests in an executable of their own, so that
# a sanitized build can afford them without the rest (heavy templates; see scripts/sanitize). Only
# built in a folder configured with STANCE_SANITIZE_SUBSET=ON; stance_tests runs them everywhere.
option(STANCE_SANITIZE_SUBSET "Build stance_solver_tests, scripts/sanitize's subset of stance_tests" OFF)
if(STANCE_SANITIZE_SUBSET)
  add_executable(stance_solver_tests $<TARGET_OBJECTS:stance_test_main> solver/test_constrained_solver.cpp)
  target_link_libraries(stance_solver_tests PRIVATE stance::stance Catch2::Catch2 stance_dev_warnings)
  target_include_directories(stance_solver_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
  add_test(NAME stance_solver_tests COMMAND stance_solver_tests)
endif()

# Cross-check against Simbody (Debian's libsimbody-dev), a separate executable so that the main tests
# do not depend on it.
find_package(Simbody QUIET)
if(STANCE_REQUIRE_SIMBODY AND NOT Simbody_FOUND)
  message(FATAL_ERROR "STANCE_REQUIRE_SIMBODY is ON but Simbody was not found (Debian: libsimbody-dev)")
endif()
if(Simbody_FOUND)
  add_executable(stance_simbody_tests $<TARGET_OBJECTS:stance_test_main> simbody/test_simbody.cpp
    simbody/test_simbody_contact.cpp)
  target_link_libraries(stance_simbody_tests PRIVATE stance::stance Catch2::Catch2 stance_dev_warnings
    ${Simbody_LIBRARIES})
  target_include_directories(stance_simbody_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Simbody's headers are not warning-clean under -Wall -Wextra -Wpedantic.
  target_include_directories(stance_simbody_tests SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
  # Debian builds Simbody without NDEBUG, and SimTKcommon/internal/StateImpl.h changes class layouts
  # when NDEBUG is defined: every translation unit of this executable must see it undefined. Compile
  # options come after the build type's -DNDEBUG on the command line.
  target_compile_options(stance_simbody_tests PRIVATE -UNDEBUG)
  # The whole-frame cross-check of the IAA engine reads the bundled running trial.
  if(TARGET stance::osim)
    target_sources(stance_simbody_tests PRIVATE simbody/test_simbody_frame.cpp)
    target_link_libraries(stance_simbody_tests PRIVATE stance::osim)
    target_compile_definitions(stance_simbody_tests PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  endif()
  add_test(NAME stance_simbody_tests COMMAND stance_simbody_tests)
endif()

# The include graph of include/stance against its layers (scripts/check_layers.py), and the checker on
# copies broken on purpose.
add_test(NAME include_layers
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/layers/test_check_layers.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/include_layers)

# Packaging: a consumer project builds against stance via add_subdirectory, find_package and pkg-config.
add_test(NAME packaging_consumer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer)

# STANCE_REQUIRE_PUGIXML and STANCE_REQUIRE_SIMBODY: a configuration that cannot find the package
# (hidden by CMAKE_DISABLE_FIND_PACKAGE_<name>) must fail, naming the option.
foreach(package pugixml Simbody)
  string(TOUPPER ${package} option)
  set(options -DSTANCE_BUILD_BENCHMARKS=OFF -DSTANCE_BUILD_EXAMPLES=OFF -DSTANCE_BUILD_TOOLS=OFF)
  if(package STREQUAL "Simbody")
    list(APPEND options -DSTANCE_BUILD_TESTS=ON)  # Simbody is looked for by the tests only
  else()
    list(APPEND options -DSTANCE_BUILD_TESTS=OFF)
  endif()
  add_test(NAME require_${package}_fails_without_it
           COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/require_${package}
                   -DCMAKE_BUILD_TYPE=Release -DCMAKE_DISABLE_FIND_PACKAGE_${package}=ON -DSTANCE_REQUIRE_${option}=ON ${options})
  set_tests_properties(require_${package}_fails_without_it PROPERTIES
    PASS_REGULAR_EXPRESSION "STANCE_REQUIRE_${option} is ON but ${package} was not found")
endforeach()

# The parsers that tools/test_stance_iaa_tool.sh applies to stance-iaa's output, on made-up output that
# they must pass and must fail (the full run checks them too, before it uses them).
add_test(NAME tool_output_checks COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/tool_output_checks.sh --self-test
         ${CMAKE_CURRENT_BINARY_DIR}/tool_output_checks)

# Compile-time algebra: a duplicated primitive must be a compile error (and only that: the control
# build of the same file without the duplicate must compile).
add_executable(duplicate_primitive_control compile_fail/duplicate_primitive.cpp)
target_compile_definitions(duplicate_primitive_control PRIVATE STANCE_COMPILE_FAIL_CONTROL)
target_link_libraries(duplicate_primitive_control PRIVATE stance::stance)
add_executable(duplicate_primitive EXCLUDE_FROM_ALL compile_fail/duplicate_primitive.cpp)
target_link_libraries(duplicate_primitive PRIVATE stance::stance)
add_test(NAME duplicate_primitive_is_rejected
         COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target duplicate_primitive)
set_tests_properties(duplicate_primitive_is_rejected PROPERTIES
  PASS_REGULAR_EXPRESSION "a primitive appears twice in a contact model")

# Heap allocations: support/allocation_counter.cpp replaces every operator new and delete and, on
# glibc, interposes malloc and its family; compiled once, linked into each executable that counts.
add_library(stance_allocation_counter OBJECT support/allocation_counter.cpp)
target_include_directories(stance_allocation_counter PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stance_allocation_counter PRIVATE stance_dev_warnings)
target_compile_features(stance_allocation_counter PRIVATE cxx_std_17)  # std::align_val_t; stance::stance is not linked

# Heap allocations after Data and the solvers are built; with the readers, also on a model read from
# its .osim file.
add_executable(stance_allocation_tests $<TARGET_OBJECTS:stance_test_main> $<TARGET_OBJECTS:stance_allocation_counter>
  test_allocation.cpp)
target_link_libraries(stance_allocation_tests PRIVATE stance::stance Catch2::Catch2 stance_dev_warnings)
target_include_directories(stance_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
if(TARGET stance::osim)
  target_link_libraries(stance_allocation_tests PRIVATE stance::osim)
  target_compile_definitions(stance_allocation_tests PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()
add_test(NAME stance_allocation_tests COMMAND stance_allocation_tests)

# Readers of OpenSim files (.sto/.mot tables, .osim models, ExternalLoads, controls, actuators), run on
# the real trials bundled in data/.
if(TARGET stance::osim)
  # The readers, the fuzz regressions and signal processing: also scripts/sanitize's CI subset
  # (stance_io_reader_tests), which leaves out trial/test_inverse_dynamics.cpp (numerics on the readers'
  # output, and the heaviest file).
  set(STANCE_IO_READER_TESTS io/test_io_storage.cpp io/test_io_osim.cpp io/test_io_osim_mapping.cpp io/test_io_xml_sets.cpp
      signal/test_signal.cpp io/test_io_fuzz_regressions.cpp)
  add_executable(stance_io_tests $<TARGET_OBJECTS:stance_test_main> ${STANCE_IO_READER_TESTS} trial/test_inverse_dynamics.cpp)
  set(STANCE_IO_TEST_TARGETS stance_io_tests)
  if(STANCE_SANITIZE_SUBSET)
    add_executable(stance_io_reader_tests $<TARGET_OBJECTS:stance_test_main> ${STANCE_IO_READER_TESTS})
    list(APPEND STANCE_IO_TEST_TARGETS stance_io_reader_tests)
  endif()
  # One unity source for stance_io_tests; the sanitized subset keeps its files apart, so that its
  # build, which runs alone in scripts/sanitize, has a file for each core.
  stance_unity_group(stance_io_tests io ${STANCE_IO_READER_TESTS} trial/test_inverse_dynamics.cpp)
  foreach(target IN LISTS STANCE_IO_TEST_TARGETS)
    target_link_libraries(${target} PRIVATE stance::osim Catch2::Catch2 stance_dev_warnings)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
    target_compile_definitions(${target} PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
    add_test(NAME ${target} COMMAND ${target})
  endforeach()

  # Whole trials, in-process (tools/programs.hpp) and through the binaries: trials through the IAA
  # engine and the stance-iaa command (test_iaa_trial), the sanity checks of every trial run and robust
  # trial input (test_trial_checks), couplers and muscle contributors (test_iaa_muscles), the output
  # files in OpenSim's and stance's formats (test_iaa_outputs).
  # The muscle layer's tests: one file per header under tests/muscle/ (paths, wrapping, force models),
  # collected here so that adding a header's test needs no edit of this file.
  file(GLOB STANCE_MUSCLE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/muscle/test_*.cpp)
  if(STANCE_MUSCLE_TESTS)
    add_executable(stance_muscle_tests $<TARGET_OBJECTS:stance_test_main> $<TARGET_OBJECTS:stance_allocation_counter>
      ${STANCE_MUSCLE_TESTS})
    target_link_libraries(stance_muscle_tests PRIVATE stance::osim Catch2::Catch2 stance_dev_warnings)
    target_include_directories(stance_muscle_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
    target_compile_definitions(stance_muscle_tests PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
    add_test(NAME stance_muscle_tests COMMAND stance_muscle_tests)
  endif()

  set(STANCE_TRIAL_TESTS trial/test_iaa_trial.cpp trial/test_trial_checks.cpp trial/test_iaa_muscles.cpp
      trial/test_trial_setup.cpp trial/test_trial_builder.cpp trial/test_iaa_outputs.cpp trial/test_native_muscles.cpp
      trial/test_trial_compare.cpp)
  add_executable(stance_iaa_trial_tests $<TARGET_OBJECTS:stance_test_main> ${STANCE_TRIAL_TESTS})
  target_link_libraries(stance_iaa_trial_tests PRIVATE stance::osim stance_tool_programs Catch2::Catch2 stance_dev_warnings Threads::Threads)
  target_include_directories(stance_iaa_trial_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
  target_compile_definitions(stance_iaa_trial_tests PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  stance_unity_group(stance_iaa_trial_tests trials ${STANCE_TRIAL_TESTS})
  add_test(NAME stance_iaa_trial_tests COMMAND stance_iaa_trial_tests)

  # scripts/sanitize --thread: analyze_trial's worker threads on the running trial, compiled alone so
  # that a ThreadSanitizer build can afford it. Only built in a folder configured with
  # STANCE_TSAN_SUBSET=ON; stance_iaa_trial_tests checks 1 against 2 threads everywhere.
  option(STANCE_TSAN_SUBSET "Build stance_trial_threads_tests, scripts/sanitize --thread's executable" OFF)
  if(STANCE_TSAN_SUBSET)
    add_executable(stance_trial_threads_tests $<TARGET_OBJECTS:stance_test_main> trial/test_trial_threads.cpp)
    target_link_libraries(stance_trial_threads_tests PRIVATE stance::osim Catch2::Catch2 stance_dev_warnings Threads::Threads)
    target_include_directories(stance_trial_threads_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
    target_compile_definitions(stance_trial_threads_tests PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
    add_test(NAME stance_trial_threads_tests COMMAND stance_trial_threads_tests)
  endif()

  # Numerical edge cases of the engine (redundant rows, singular M, far CoPs, non-finite outputs), the
  # weighted least-squares solver and ConstraintSystem, on the real models and trials too (hence here, with
  # the readers); it counts heap allocations (support/allocation_counter.hpp).
  # iaa/test_iaa_reference.cpp: the engine's total contributor against a dense KKT solve built apart. In the
  # unity source it adds 28 s of CPU to the group's 161 s, against 52 s on its own (it instantiates the
  # same engine and trial code in double).
  set(STANCE_NUMERICS_TESTS iaa/test_iaa_numerics.cpp solver/test_weighted_solver.cpp contact/test_constraint_system.cpp
      iaa/test_iaa_reference.cpp)
  add_executable(stance_numerics_tests $<TARGET_OBJECTS:stance_test_main> $<TARGET_OBJECTS:stance_allocation_counter>
    ${STANCE_NUMERICS_TESTS})
  stance_unity_group(stance_numerics_tests numerics ${STANCE_NUMERICS_TESTS})
  target_link_libraries(stance_numerics_tests PRIVATE stance::osim Catch2::Catch2 stance_dev_warnings Threads::Threads)
  target_include_directories(stance_numerics_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
  target_compile_definitions(stance_numerics_tests PRIVATE STANCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  add_test(NAME stance_numerics_tests COMMAND stance_numerics_tests)

  if(TARGET stance_compare)
    # The papers' findings on the demo's trials (stance-compare's tables and CSV files, the plots).
    # Debian's python3 first: it is the one python3-matplotlib installs into.
    find_program(STANCE_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
    find_program(STANCE_PYTHON3 python3)
    if(STANCE_PYTHON3)
      add_test(NAME demo_findings COMMAND ${STANCE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_demo_findings.py
               $<TARGET_FILE:stance_compare> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/demo_findings
               ${PROJECT_SOURCE_DIR}/scripts/plot_demo.py $<TARGET_FILE:stance_iaa>)
      # Its parsers on made-up output they must pass and must fail (demo_findings runs them too).
      add_test(NAME demo_findings_self_test COMMAND ${STANCE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_demo_findings.py --self-test)
    else()
      message(WARNING "python3 not found: the demo_findings test is not run")
    endif()
  endif()
  if(TARGET stance_iaa)
    add_test(NAME stance_iaa_tool COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_stance_iaa_tool.sh
             $<TARGET_FILE:stance_iaa> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/stance_iaa_tool)
  endif()
else()
  message(WARNING "pugixml not found: the OpenSim readers (stance::osim) and their tests are not built")
endif()

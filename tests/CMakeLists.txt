find_package(Catch2 REQUIRED)
add_executable(stance_tests main.cpp
  test_spatial.cpp
  test_coordinate_function.cpp
  test_joint.cpp
  test_jacobian.cpp
  test_dynamics.cpp
  test_model_errors.cpp
  test_contact_primitives.cpp)
target_link_libraries(stance_tests PRIVATE stance::stance Catch2::Catch2 stance_dev_warnings)
target_include_directories(stance_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME stance_tests COMMAND stance_tests)

# Packaging: a consumer project builds against stance via add_subdirectory, find_package and pkg-config.
add_test(NAME packaging_consumer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer)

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

find_package(Catch2 REQUIRED)
add_executable(stance_tests main.cpp
  test_spatial.cpp
  test_coordinate_function.cpp
  test_joint.cpp
  test_jacobian.cpp
  test_dynamics.cpp
  test_model_errors.cpp)
target_link_libraries(stance_tests PRIVATE stance::stance Catch2::Catch2 stance_dev_warnings)
target_include_directories(stance_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME stance_tests COMMAND stance_tests)

# Packaging: a consumer project builds against stance via add_subdirectory, find_package and pkg-config.
add_test(NAME packaging_consumer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer)

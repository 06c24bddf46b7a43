foreach(example quickstart reference_gait_model_summary custom_primitive)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE stance::stance stance_dev_warnings)
  target_include_directories(${example} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()

if(STANCE_BUILD_TESTS)
  add_test(NAME example_quickstart COMMAND quickstart)
  add_test(NAME example_custom_primitive COMMAND custom_primitive)
  # Their checks on deliberately wrong results: each must be caught (the programs exit 0 only then).
  add_test(NAME example_quickstart_catches_wrong_results COMMAND quickstart --wrong)
  add_test(NAME example_custom_primitive_catches_wrong_rows COMMAND custom_primitive --wrong)
endif()

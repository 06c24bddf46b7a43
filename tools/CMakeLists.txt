# Command-line programs. stance-iaa and stance-compare need the OpenSim readers (stance::osim, i.e. pugixml).
if(TARGET stance::osim)
  find_package(Threads REQUIRED)
  # The programs' code (tools/programs.hpp), compiled once for the executables and the tests that run
  # it in-process; not installed.
  add_library(stance_tool_programs STATIC stance_iaa.cpp stance_compare.cpp)
  # One unity source: both programs instantiate the same trial pipeline, which then compiles once
  # (at -O3, 63 s for both instead of 61 s and 45 s).
  set_target_properties(stance_tool_programs PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  target_include_directories(stance_tool_programs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(stance_tool_programs PUBLIC stance::osim Threads::Threads)
  if(TARGET stance_dev_warnings)
    target_link_libraries(stance_tool_programs PRIVATE stance_dev_warnings)
  endif()
  if(STANCE_BUILD_TOOLS)
    # stance_add_tool(<target> <program name> <main source>): a command on the OpenSim readers, installed.
    function(stance_add_tool target program source)
      add_executable(${target} ${source})
      set_target_properties(${target} PROPERTIES OUTPUT_NAME ${program})
      target_link_libraries(${target} PRIVATE stance_tool_programs)
      if(TARGET stance_dev_warnings)
        target_link_libraries(${target} PRIVATE stance_dev_warnings)
      endif()
      if(STANCE_INSTALL)
        install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
      endif()
    endfunction()
    stance_add_tool(stance_iaa stance-iaa stance_iaa_main.cpp)
    # The papers' contact-model comparison on one trial (the demo's main program).
    stance_add_tool(stance_compare stance-compare stance_compare_main.cpp)
  endif()
else()
  message(WARNING "pugixml not found: stance-iaa and stance-compare (which read OpenSim files) are not built")
endif()

# The Python module `stance` (docs/python.md): pybind11 and NumPy from Debian (pybind11-dev,
# python3-dev, python3-numpy; python3-pytest for its tests). The C++ library stays header-only: only
# this module links Python. Configured by the top-level CMakeLists.txt, which found Python3 and
# pybind11 (STANCE_BUILD_PYTHON).
# NO_EXTRAS: no link-time optimization (its serial LTRANS jobs warn and double the link time).
pybind11_add_module(stance_python MODULE NO_EXTRAS stance_python.cpp)
set_target_properties(stance_python PROPERTIES OUTPUT_NAME stance
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(stance_python PRIVATE stance::osim stance_dev_warnings)
# Results, not speed, are what a test run needs, and -O1 halves the module's compile time of -O3 on
# CI's two cores; installed builds (CMAKE_BUILD_TYPE Release, STANCE_PYTHON_FAST_BUILD OFF) keep -O3.
option(STANCE_PYTHON_FAST_BUILD "Compile the Python module at -O1 (tests); OFF: the build type's flags" OFF)
if(STANCE_PYTHON_FAST_BUILD)
  target_compile_options(stance_python PRIVATE -O1)
endif()

if(STANCE_INSTALL)
  # Where the interpreter finds it: <prefix>/lib/python3.X/dist-packages when that is on its path
  # (Debian's /usr/bin/python3 for the default prefix /usr/local), else its own platlib directory
  # (Python3_SITEARCH; /usr/lib/python3/dist-packages on Debian).
  set(_stance_site lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c
      "import sys; print(any(p.rstrip('/') == sys.argv[1] for p in sys.path))" "${CMAKE_INSTALL_PREFIX}/${_stance_site}"
    OUTPUT_VARIABLE _stance_on_path OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _stance_on_path STREQUAL "True")
    set(_stance_site ${Python3_SITEARCH})
  endif()
  set(STANCE_PYTHON_INSTALL_DIR ${_stance_site} CACHE STRING "Where `cmake --install` puts the Python module")
  install(TARGETS stance_python LIBRARY DESTINATION ${STANCE_PYTHON_INSTALL_DIR} COMPONENT python)
endif()

if(STANCE_BUILD_TESTS)
  # pytest from the interpreter the module was built for, on the module of this build tree; the
  # stance-iaa command's outputs are the reference of the IAA test, stance-compare's tables of the
  # comparison's.
  add_test(NAME python_tests
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set(_stance_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "STANCE_DATA=${PROJECT_SOURCE_DIR}/data")
  if(TARGET stance_iaa)
    list(APPEND _stance_env "STANCE_IAA=$<TARGET_FILE:stance_iaa>")
  endif()
  if(TARGET stance_compare)
    list(APPEND _stance_env "STANCE_COMPARE=$<TARGET_FILE:stance_compare>")
  endif()
  set_tests_properties(python_tests PROPERTIES ENVIRONMENT "${_stance_env}")
endif()

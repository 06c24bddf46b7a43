cmake_minimum_required(VERSION 3.16)
project(stance VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Constrained multibody dynamics and induced acceleration analysis of human gait")

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(STANCE_IS_TOP_LEVEL ON)
else()
  set(STANCE_IS_TOP_LEVEL OFF)
endif()

option(STANCE_INSTALL "Generate install rules for stance" ON)
option(STANCE_BUILD_TESTS "Build the stance tests" ${STANCE_IS_TOP_LEVEL})
option(STANCE_BUILD_BENCHMARKS "Build the stance benchmarks" ${STANCE_IS_TOP_LEVEL})
option(STANCE_BUILD_EXAMPLES "Build the stance examples" ${STANCE_IS_TOP_LEVEL})
option(STANCE_BUILD_TOOLS "Build the stance command-line tools" ${STANCE_IS_TOP_LEVEL})
# Without pugixml the OpenSim readers, the tools and their tests are left out, and without Simbody
# the cross-check tests: by default with a warning only, so that ctest passes on what remains. CI
# (scripts/test) turns both on, so that a missing package fails the configuration instead.
option(STANCE_REQUIRE_PUGIXML "Fail the configuration if pugixml is not found" OFF)
option(STANCE_REQUIRE_SIMBODY "Fail the configuration if Simbody is not found (with STANCE_BUILD_TESTS)" OFF)

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(stance INTERFACE)
add_library(stance::stance ALIAS stance)
target_include_directories(stance INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(stance INTERFACE Eigen3::Eigen)
target_compile_features(stance INTERFACE cxx_std_17)

# stance::osim: the OpenSim XML readers (.osim models, ExternalLoads, ControlSet, actuator sets). Also
# header-only; it is a separate target because it needs pugixml, which the core does not.
find_package(pugixml QUIET)
if(STANCE_REQUIRE_PUGIXML AND NOT pugixml_FOUND)
  message(FATAL_ERROR "STANCE_REQUIRE_PUGIXML is ON but pugixml was not found (Debian: libpugixml-dev)")
endif()
if(pugixml_FOUND)
  add_library(stance_osim INTERFACE)
  add_library(stance::osim ALIAS stance_osim)
  set_target_properties(stance_osim PROPERTIES EXPORT_NAME osim)
  target_link_libraries(stance_osim INTERFACE stance pugixml::pugixml)
endif()

if(STANCE_IS_TOP_LEVEL)
  # Warnings for our own targets only; consumers of stance::stance never see these flags.
  add_library(stance_dev_warnings INTERFACE)
  target_compile_options(stance_dev_warnings INTERFACE -Wall -Wextra -Wpedantic)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

if(STANCE_INSTALL)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/stance DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS stance EXPORT stanceTargets)
  if(TARGET stance_osim)
    install(TARGETS stance_osim EXPORT stanceTargets)
  endif()
  install(EXPORT stanceTargets NAMESPACE stance:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/stance)
  configure_package_config_file(cmake/stanceConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/stanceConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/stance)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/stanceConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/stanceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/stanceConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/stance)
  configure_file(cmake/stance.pc.in ${CMAKE_CURRENT_BINARY_DIR}/stance.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/stance.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
endif()

# The Python module (python/, docs/python.md): on when pybind11, Python's headers and NumPy are found,
# and the OpenSim readers it reads files with; its install rule needs it built (`cmake --build`
# first). Debian's /usr/bin/python3 first, whose packages (python3-numpy, python3-pytest) the module
# and its tests use; -DPython3_EXECUTABLE=... another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.7 QUIET COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
# Top level only, as the tools: a project that adds stance with add_subdirectory builds what it uses.
if(STANCE_IS_TOP_LEVEL AND TARGET stance::osim AND Python3_NumPy_FOUND AND pybind11_FOUND)
  set(STANCE_PYTHON_DEFAULT ON)
else()
  set(STANCE_PYTHON_DEFAULT OFF)
endif()
option(STANCE_BUILD_PYTHON "Build the Python module stance (needs pybind11, Python 3 headers, NumPy, pugixml)"
  ${STANCE_PYTHON_DEFAULT})
if(STANCE_BUILD_PYTHON)
  if(NOT (TARGET stance::osim AND Python3_NumPy_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "STANCE_BUILD_PYTHON is ON but pybind11, Python 3's headers, NumPy or pugixml was not found "
      "(Debian: pybind11-dev python3-dev python3-numpy libpugixml-dev)")
  endif()
endif()

# The tests run the tools' code in-process (tools/programs.hpp): the folder is needed for either.
if(STANCE_BUILD_TOOLS OR STANCE_BUILD_TESTS)
  add_subdirectory(tools)
endif()
if(STANCE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(STANCE_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(STANCE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(STANCE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

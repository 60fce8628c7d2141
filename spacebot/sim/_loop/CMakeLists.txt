# The compiled loop: the Python extension spacebot.sim._loop._core and the standalone benchmark
# executable, both from loop.hpp and the headers of its parts (model, plant, sensors, estimator,
# observer, laws, controller; spec.hpp the typed boundary, spec_text.hpp its text form), each one
# translation unit.
#
# Pinocchio is used header-only (its algorithms are instantiated here, with hidden visibility),
# so nothing binds to the pin wheel's libpinocchio_default.so and no ABI has to match it. The
# headers come from the cmeel prefix of the Python environment (the libpinocchio wheel ships
# Pinocchio's CMake config there; the cmeel-eigen and cmeel-boost wheels ship Eigen and Boost).
#
# Used as a subdirectory of the repository's CMakeLists.txt (scikit-build-core, the module) or as
# a project of its own (spacebot bench, the executable):
#   cmake -S spacebot/sim/_loop -B build/bench -DSPACEBOT_BUILD_MODULE=OFF -DSPACEBOT_BUILD_BENCH=ON
cmake_minimum_required(VERSION 3.18)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  project(spacebot_loop LANGUAGES CXX)
endif()

option(SPACEBOT_BUILD_MODULE "Build the Python extension spacebot.sim._loop._core" ON)
option(SPACEBOT_BUILD_BENCH "Build the standalone benchmark executable spacebot_loop_bench" OFF)
option(SPACEBOT_NATIVE "Compile for this machine's CPU (-march=native); the default is portable" OFF)

# The build stamp: a hash of the sources this build uses (every .hpp and .cpp here and this file),
# compiled into both targets. spacebot.sim.extension.source_hash computes the same from the package's
# files and refuses an extension built from other sources (a stale build) with the command that fixes it.
file(GLOB SPACEBOT_LOOP_SOURCES LIST_DIRECTORIES false CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.hpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt")
list(SORT SPACEBOT_LOOP_SOURCES)
set(_stamp "")
foreach(_file IN LISTS SPACEBOT_LOOP_SOURCES)
  get_filename_component(_name "${_file}" NAME)
  file(SHA256 "${_file}" _file_hash)
  string(APPEND _stamp "${_name} ${_file_hash}\n")
endforeach()
string(SHA256 SPACEBOT_SOURCE_HASH "${_stamp}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SPACEBOT_LOOP_SOURCES})
message(STATUS "spacebot: source hash ${SPACEBOT_SOURCE_HASH}")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

# A rebuild in the same build folder reuses its objects even though pip builds every time in a fresh isolated
# environment, with new paths to nanobind's and Pinocchio's files: the build reads them through fixed paths in the
# build folder (a symbolic link to each prefix, a copy of nanobind that is rewritten only where a file changed),
# and the dependency files leave out the system headers (Pinocchio, Eigen, Boost: -isystem), whose new copies
# would otherwise look newer than every object.
set(SPACEBOT_DEPS_DIR "${CMAKE_BINARY_DIR}/_deps")
file(MAKE_DIRECTORY "${SPACEBOT_DEPS_DIR}")
set(CMAKE_DEPFILE_FLAGS_CXX "-MMD -MT <DEP_TARGET> -MF <DEP_FILE>")

if(SPACEBOT_BUILD_MODULE)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
else()
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter)
endif()

# The cmeel prefix (site-packages/cmeel.prefix) of the interpreter that builds us: in pip's
# isolated build environment that is where the build requirements were installed.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE SPACEBOT_CMEEL_PREFIX
  OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET
  RESULT_VARIABLE _cmeel_status)
if(NOT _cmeel_status EQUAL 0 OR SPACEBOT_CMEEL_PREFIX STREQUAL "")
  message(FATAL_ERROR "`${Python_EXECUTABLE} -m cmeel cmake` failed: install the build requirements "
                      "(pip install cmeel-eigen libpinocchio) or build with `pip install .`")
endif()
string(REPLACE ":" ";" _cmeel_prefixes "${SPACEBOT_CMEEL_PREFIX}")
set(SPACEBOT_CMEEL_PREFIX "")
set(_index 0)
foreach(_prefix IN LISTS _cmeel_prefixes)
  set(_link "${SPACEBOT_DEPS_DIR}/cmeel${_index}")
  file(REMOVE "${_link}")
  file(CREATE_LINK "${_prefix}" "${_link}" SYMBOLIC)
  list(APPEND SPACEBOT_CMEEL_PREFIX "${_link}")
  math(EXPR _index "${_index} + 1")
endforeach()
list(PREPEND CMAKE_PREFIX_PATH ${SPACEBOT_CMEEL_PREFIX})
message(STATUS "spacebot: cmeel prefix ${SPACEBOT_CMEEL_PREFIX}")

find_package(Eigen3 3.4 CONFIG REQUIRED)

# Pinocchio's config (lib/cmake/pinocchio in the libpinocchio wheel) names the headers, their
# compile definitions and its version. Its find_package() would also look for every optional
# dependency of the compiled libraries (urdfdom headers, coal, OpenMP), which the wheels do not all
# ship and which the header-only algorithms do not need: read the config's files instead.
find_file(
  SPACEBOT_PINOCCHIO_TARGETS pinocchioTargets.cmake
  PATHS ${SPACEBOT_CMEEL_PREFIX}
  PATH_SUFFIXES lib/cmake/pinocchio lib64/cmake/pinocchio
  NO_DEFAULT_PATH REQUIRED)
get_filename_component(_pinocchio_cmake_dir "${SPACEBOT_PINOCCHIO_TARGETS}" DIRECTORY)
get_filename_component(SPACEBOT_PINOCCHIO_PREFIX "${_pinocchio_cmake_dir}/../../.." ABSOLUTE)
file(STRINGS "${_pinocchio_cmake_dir}/pinocchioConfigVersion.cmake" _pinocchio_version
     REGEX "set\\(PACKAGE_VERSION \"[0-9.]+\"\\)")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" SPACEBOT_PINOCCHIO_VERSION "${_pinocchio_version}")
if(SPACEBOT_PINOCCHIO_VERSION VERSION_LESS 4.1)
  message(FATAL_ERROR "spacebot's compiled loop needs Pinocchio >= 4.1 headers, found "
                      "'${SPACEBOT_PINOCCHIO_VERSION}' in ${SPACEBOT_PINOCCHIO_PREFIX}: pip install 'libpinocchio>=4.1'")
endif()
# the definitions of the pinocchio::pinocchio_headers target (its first INTERFACE_COMPILE_DEFINITIONS)
file(STRINGS "${SPACEBOT_PINOCCHIO_TARGETS}" _pinocchio_definitions REGEX "INTERFACE_COMPILE_DEFINITIONS" LIMIT_COUNT 1)
string(REGEX MATCH "\"[^\"]*\"" _pinocchio_definitions "${_pinocchio_definitions}")
string(REPLACE "\"" "" _pinocchio_definitions "${_pinocchio_definitions}")
string(REPLACE "\\;" ";" SPACEBOT_PINOCCHIO_DEFINITIONS "${_pinocchio_definitions}")
find_path(
  SPACEBOT_BOOST_INCLUDE_DIR boost/variant.hpp
  PATHS ${SPACEBOT_CMEEL_PREFIX}
  PATH_SUFFIXES include
  NO_DEFAULT_PATH REQUIRED)
message(STATUS "spacebot: Pinocchio ${SPACEBOT_PINOCCHIO_VERSION} headers in ${SPACEBOT_PINOCCHIO_PREFIX}/include "
               "(${SPACEBOT_PINOCCHIO_DEFINITIONS}), Eigen ${Eigen3_VERSION}")

# Pinocchio's headers with their definitions, and none of its libraries.
add_library(spacebot_pinocchio_headers INTERFACE)
target_include_directories(
  spacebot_pinocchio_headers SYSTEM INTERFACE "${SPACEBOT_PINOCCHIO_PREFIX}/include" "${SPACEBOT_BOOST_INCLUDE_DIR}"
                                              $<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>)
# the headers' versions are on the command line: the dependency files leave the system headers out (above), so a
# new Pinocchio or Eigen rebuilds the objects through the changed command instead
target_compile_definitions(
  spacebot_pinocchio_headers INTERFACE ${SPACEBOT_PINOCCHIO_DEFINITIONS} SPACEBOT_SOURCE_HASH="${SPACEBOT_SOURCE_HASH}"
  SPACEBOT_HEADER_VERSIONS="pinocchio-${SPACEBOT_PINOCCHIO_VERSION},eigen-${Eigen3_VERSION}")
if(SPACEBOT_NATIVE)
  target_compile_options(spacebot_pinocchio_headers INTERFACE -march=native)
endif()

if(SPACEBOT_BUILD_MODULE)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_VARIABLE _nanobind_cmake_dir
    OUTPUT_STRIP_TRAILING_WHITESPACE)
  # nanobind's sources and headers copied into the build folder, each file rewritten only when it differs
  get_filename_component(_nanobind_dir "${_nanobind_cmake_dir}" DIRECTORY)
  file(GLOB_RECURSE _nanobind_files RELATIVE "${_nanobind_dir}" "${_nanobind_dir}/cmake/*" "${_nanobind_dir}/include/*"
       "${_nanobind_dir}/src/*" "${_nanobind_dir}/ext/*")
  foreach(_file IN LISTS _nanobind_files)
    configure_file("${_nanobind_dir}/${_file}" "${SPACEBOT_DEPS_DIR}/nanobind/${_file}" COPYONLY)
  endforeach()
  set(nanobind_ROOT "${SPACEBOT_DEPS_DIR}/nanobind/cmake")
  find_package(nanobind CONFIG REQUIRED)
  # NOMINSIZE: nanobind would compile the module with -Os, which makes this loop about 4x slower
  nanobind_add_module(_core NB_STATIC NOMINSIZE core.cpp)
  target_link_libraries(_core PRIVATE spacebot_pinocchio_headers)
  install(TARGETS _core LIBRARY DESTINATION spacebot/sim/_loop)
endif()

if(SPACEBOT_BUILD_BENCH)
  add_executable(spacebot_loop_bench bench_main.cpp)
  target_link_libraries(spacebot_loop_bench PRIVATE spacebot_pinocchio_headers)
endif()

# Top level: the engine library, its Python module and (optionally) the C++ tests.
cmake_minimum_required(VERSION 3.20)
project(spinodal LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SPINODAL_NATIVE "Optimise for the building machine (-march=native)" ON)
option(SPINODAL_PYTHON "Build the Python module" ON)
option(SPINODAL_TESTS "Build the C++ tests" OFF)

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)

# Eigen and pybind11 come from PyPI packages (cmeel-eigen, pybind11): ask Python where.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import sys, os; print(';'.join(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))))"
  OUTPUT_VARIABLE SPINODAL_CMEEL_PREFIXES OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import pybind11; print(pybind11.get_cmake_dir())"
  OUTPUT_VARIABLE SPINODAL_PYBIND11_DIR OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
list(APPEND CMAKE_PREFIX_PATH ${SPINODAL_CMEEL_PREFIXES} ${SPINODAL_PYBIND11_DIR})
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# MPI (docs/mpi.md): on when an MPI is found (Open MPI from PyPI lives in the virtual
# environment: its prefix is searched first), else the serial engine alone.
if(DEFINED ENV{VIRTUAL_ENV} AND NOT DEFINED MPI_HOME)
  set(MPI_HOME "$ENV{VIRTUAL_ENV}")
endif()
find_package(MPI COMPONENTS CXX)
option(SPINODAL_MPI "One run across MPI ranks (needs MPI)" ${MPI_CXX_FOUND})
if(SPINODAL_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "SPINODAL_MPI=ON but no MPI was found (set MPI_HOME)")
endif()
message(STATUS "spinodal: MPI ${SPINODAL_MPI}")

add_subdirectory(engine)

if(SPINODAL_PYTHON)
  find_package(pybind11 CONFIG REQUIRED)
  # The engine's identity (source hash, git commit of CMAKE_SOURCE_DIR), regenerated at
  # every build so that a changed source or commit never goes unrecorded; only a changed
  # identity recompiles (one small file).
  set(SPINODAL_IDENTITY_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/engine_identity.cpp)
  add_custom_target(engine_identity
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${SPINODAL_IDENTITY_CPP}
            -DPython_EXECUTABLE=${Python_EXECUTABLE}
            -P ${CMAKE_SOURCE_DIR}/cmake/engine_identity.cmake
    BYPRODUCTS ${SPINODAL_IDENTITY_CPP}
    COMMENT "Engine identity"
    VERBATIM)
  pybind11_add_module(_engine python/src/bindings.cpp ${SPINODAL_IDENTITY_CPP})
  add_dependencies(_engine engine_identity)
  target_link_libraries(_engine PRIVATE spinodal_engine)
  install(TARGETS _engine DESTINATION spinodal)
endif()

if(SPINODAL_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

# C++ unit tests of the engine, run through ctest.
foreach(name test_kernel test_eos test_brute_force test_cell_grid test_h_prediction
             test_pair_select test_particle_fields)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE spinodal_engine)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic ${SPINODAL_OPT_FLAGS})
  add_test(NAME ${name} COMMAND ${name})
endforeach()

# The pair selection as a generic x86-64 build has it (SPINODAL_NATIVE=OFF): the vector
# forms called out of line through their target attributes, the scalar form without FMA.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  add_executable(test_pair_select_generic test_pair_select.cpp
                 ${PROJECT_SOURCE_DIR}/engine/src/select_path.cpp)
  target_include_directories(test_pair_select_generic PRIVATE ${PROJECT_SOURCE_DIR}/engine/include)
  target_compile_options(test_pair_select_generic PRIVATE -Wall -Wextra -Wpedantic -O3
                         -fno-math-errno -fno-trapping-math -march=x86-64 -mtune=generic)
  add_test(NAME test_pair_select_generic COMMAND test_pair_select_generic)
endif()

# One run across MPI ranks against the serial run, on 1, 2 and 3 ranks (oversubscribed:
# CI machines may have fewer cores). Open MPI refuses root unless told. mpirun's session
# directory ($TMPDIR/ompi.<pid>) goes to the build tree: a killed mpirun elsewhere leaves
# its directory in /tmp, and a later mpirun given the same pid fails to start its PMIx
# listener.
if(SPINODAL_MPI)
  set(mpi_session_dir ${CMAKE_CURRENT_BINARY_DIR}/mpi_session)
  file(MAKE_DIRECTORY ${mpi_session_dir})
  # One test executable run on each of the given rank counts.
  function(add_mpi_test name)
    add_executable(${name} ${name}.cpp)
    target_link_libraries(${name} PRIVATE spinodal_engine)
    target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic)
    foreach(ranks ${ARGN})
      add_test(NAME ${name}_${ranks}
               COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} --oversubscribe
                       ${MPIEXEC_PREFLAGS} $<TARGET_FILE:${name}> ${MPIEXEC_POSTFLAGS})
      set_tests_properties(${name}_${ranks} PROPERTIES
        ENVIRONMENT
        "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;TMPDIR=${mpi_session_dir}")
    endforeach()
  endfunction()
  add_mpi_test(test_mpi_step 1 2 3)
  # The halo's neighbour graph (mpi/neighbour_graph.hpp) on 2 to 4 ranks.
  add_mpi_test(test_neighbour_graph 2 3 4)
endif()

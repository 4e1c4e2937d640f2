# C++ unit tests of the engine, run through ctest.
foreach(name test_kernel test_eos test_brute_force test_cell_grid)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE spinodal_engine)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic)
  add_test(NAME ${name} COMMAND ${name})
endforeach()

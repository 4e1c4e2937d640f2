# The SPH engine: one static library, one physics concern per source file.
add_library(spinodal_engine STATIC
  src/cell_grid.cpp
  src/conduction.cpp
  src/density.cpp
  src/density_pairs.cpp
  src/errors.cpp
  src/forces.cpp
  src/particles.cpp
  src/select_path.cpp
  src/simulation.cpp
  src/thermodynamics.cpp
  src/thermostat.cpp
  src/timestep.cpp)
target_include_directories(spinodal_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spinodal_engine PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)

# One run across MPI ranks (docs/mpi.md): the decomposition, halo and distributed step.
if(SPINODAL_MPI)
  target_sources(spinodal_engine PRIVATE
    src/mpi/communicator.cpp
    src/mpi/distributed.cpp
    src/mpi/domain.cpp
    src/mpi/halo.cpp
    src/mpi/neighbour_graph.cpp
    src/mpi/particle_rows.cpp)
  target_link_libraries(spinodal_engine PUBLIC MPI::MPI_CXX)
  target_compile_definitions(spinodal_engine PUBLIC SPINODAL_MPI)
else()
  target_sources(spinodal_engine PRIVATE src/no_mpi.cpp)
endif()

# -fno-math-errno and -fno-trapping-math let GCC vectorise the branch-free pair loops: a
# sqrt that sets errno, or a division or comparison that could raise an FP exception under
# a select, is otherwise kept scalar on AVX2 (AVX-512 masks hide it). No code here reads
# errno or FP exception flags; NaN and Inf still propagate and are still caught.
set(SPINODAL_OPT_FLAGS -O3 -fno-math-errno -fno-trapping-math)
if(SPINODAL_NATIVE)
  list(APPEND SPINODAL_OPT_FLAGS -march=native)
  # GCC keeps to 256-bit vectors on AVX-512 machines unless told otherwise; the pair
  # loops are arithmetic-bound and gain from the full width. SPINODAL_VECTOR_WIDTH=256
  # builds the narrower loops, to compare the two on an AVX-512 CPU (docs/performance.md).
  set(SPINODAL_VECTOR_WIDTH 512 CACHE STRING "Preferred vector width of the compiler's loops (256 or 512)")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-mprefer-vector-width=${SPINODAL_VECTOR_WIDTH} SPINODAL_HAS_VECTOR_WIDTH_${SPINODAL_VECTOR_WIDTH})
  if(SPINODAL_HAS_VECTOR_WIDTH_${SPINODAL_VECTOR_WIDTH})
    list(APPEND SPINODAL_OPT_FLAGS -mprefer-vector-width=${SPINODAL_VECTOR_WIDTH})
  endif()
endif()
target_compile_options(spinodal_engine PRIVATE -Wall -Wextra -Wpedantic -Wshadow ${SPINODAL_OPT_FLAGS})
# The C++ tests compile the engine's inline headers (the pair selection) with these flags too.
set(SPINODAL_OPT_FLAGS "${SPINODAL_OPT_FLAGS}" PARENT_SCOPE)
list(JOIN SPINODAL_OPT_FLAGS " " SPINODAL_FLAGS_STRING)
target_compile_definitions(spinodal_engine PRIVATE
  SPINODAL_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  SPINODAL_FLAGS="${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_RELEASE} ${SPINODAL_FLAGS_STRING} ${OpenMP_CXX_FLAGS}")
# GCC 12 reports a false -Wmaybe-uninitialized inside its own AVX-512 intrinsics when
# Eigen's packet code is inlined (simulation.cpp's reductions); nothing of ours is involved.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/simulation.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()

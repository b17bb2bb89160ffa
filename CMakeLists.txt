cmake_minimum_required(VERSION 3.18)
project(discrete_elastica C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(ELASTICA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ELASTICA_WERROR "Treat warnings in the engine and the CLI as errors (CI)" OFF)
# The mutation check (tests/mutation/run.sh) builds the engine as a shared library, so that a
# mutated engine file relinks one library and not every test.
option(ELASTICA_ENGINE_SHARED "Build the engine as a shared library (mutation check)" OFF)
# Warnings of our own code: -Wall -Wextra (and -Werror with ELASTICA_WERROR).
set(ELASTICA_WARNINGS -Wall -Wextra -Wshadow)
set(ELASTICA_TEST_WARNINGS ${ELASTICA_WARNINGS}) # shown, never errors
if(ELASTICA_WERROR)
  list(APPEND ELASTICA_WARNINGS -Werror)
endif()
if(ELASTICA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# SuiteSparse from Debian (libsuitesparse-dev): CHOLMOD and UMFPACK.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(UMFPACK_LIBRARY umfpack REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
find_library(MATH_LIBRARY m)
# OpenMP (libgomp, already a dependency of Debian's CHOLMOD): the engine's per-vertex loops.
find_package(OpenMP REQUIRED COMPONENTS C)

file(GLOB ELASTICA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/source/elastica/src/*.c)
if(ELASTICA_ENGINE_SHARED)
  add_library(elastica_engine SHARED ${ELASTICA_SOURCES})
else()
  add_library(elastica_engine STATIC ${ELASTICA_SOURCES})
endif()
set_target_properties(elastica_engine PROPERTIES OUTPUT_NAME elastica POSITION_INDEPENDENT_CODE ON)
target_include_directories(elastica_engine
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/source/elastica/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/source/elastica/src ${SUITESPARSE_INCLUDE_DIR}/..)
target_compile_options(elastica_engine PRIVATE ${ELASTICA_WARNINGS})
# No contraction of a * b + c into FMA: the same source gives the same bits whatever the
# target's instruction set (deterministic evaluation).
target_compile_options(elastica_engine PRIVATE -ffp-contract=off)
# supernodal.c's loops over a supernode's rows are vectorized at -O3 (GCC's -O2 does not);
# vectorized across rows, each row's operations keep their order, so the bits are the same.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/source/elastica/src/supernodal.c
  PROPERTIES COMPILE_OPTIONS -O3)
target_link_libraries(elastica_engine PUBLIC ${UMFPACK_LIBRARY} ${CHOLMOD_LIBRARY}
  ${SUITESPARSECONFIG_LIBRARY} ${MATH_LIBRARY} OpenMP::OpenMP_C ${CMAKE_DL_LIBS})

# Command-line tool `elastica`: main.c on a static library of the other source/cli files
# (mesh I/O, generators, selection, transforms), which the benchmark and the CLI unit
# tests link too.
file(GLOB ELASTICA_CLI_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/source/cli/*.c)
list(REMOVE_ITEM ELASTICA_CLI_LIB_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/source/cli/main.c)
add_library(elastica_cli_lib STATIC ${ELASTICA_CLI_LIB_SOURCES})
target_include_directories(elastica_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/source/cli)
target_compile_options(elastica_cli_lib PRIVATE ${ELASTICA_WARNINGS})
target_link_libraries(elastica_cli_lib PUBLIC elastica_engine)
add_executable(elastica_cli ${CMAKE_CURRENT_SOURCE_DIR}/source/cli/main.c)
set_target_properties(elastica_cli PROPERTIES OUTPUT_NAME elastica)
target_compile_options(elastica_cli PRIVATE ${ELASTICA_WARNINGS})
target_link_libraries(elastica_cli PRIVATE elastica_cli_lib)

# Benchmark: bench/*.c with the CLI's generators and selection (elastica_cli_lib).
file(GLOB ELASTICA_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.c)
add_executable(elastica_bench ${ELASTICA_BENCH_SOURCES})
target_include_directories(elastica_bench PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/source/elastica/src ${SUITESPARSE_INCLUDE_DIR}/..)
target_compile_options(elastica_bench PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(elastica_bench PRIVATE elastica_cli_lib)

# Engine tests: every tests/engine/test_*.c is one executable and one CTest test.
enable_testing()
file(GLOB ELASTICA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/engine/test_*.c)
file(GLOB ELASTICA_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/engine/support/*.c)
foreach(src ${ELASTICA_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${ELASTICA_TEST_SUPPORT})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests/engine/support
    ${CMAKE_CURRENT_SOURCE_DIR}/source/elastica/src ${SUITESPARSE_INCLUDE_DIR}/..)
  target_compile_options(${name} PRIVATE ${ELASTICA_TEST_WARNINGS})
  target_link_libraries(${name} PRIVATE elastica_engine)
  add_test(NAME engine.${name} COMMAND ${name})
endforeach()

# CLI tests: the unit tests of the CLI's library parts, and the commands end to end.
add_executable(test_cli_units ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/test_cli_units.c)
target_compile_options(test_cli_units PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(test_cli_units PRIVATE elastica_cli_lib)
add_test(NAME cli.units COMMAND test_cli_units ${CMAKE_CURRENT_BINARY_DIR}/cli-test-units)
add_test(NAME cli.commands COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/test_cli.sh
  $<TARGET_FILE:elastica_cli> ${CMAKE_CURRENT_BINARY_DIR}/cli-test-commands)

# The detail modes compared on one mesh, region and motion (bench/detail; CGAL: bench/cgal).
add_executable(elastica_detail_bench ${CMAKE_CURRENT_SOURCE_DIR}/bench/detail/detail_bench.c)
target_link_libraries(elastica_detail_bench PRIVATE elastica_cli_lib)
# The detail modes on real meshes against CGAL's recorded figures (tests/detail).
add_test(NAME detail.real_meshes COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tests/detail/real_meshes.sh
  $<TARGET_FILE:elastica_detail_bench> $<TARGET_FILE:elastica_cli>
  ${CMAKE_CURRENT_BINARY_DIR}/detail-real)

# CGAL's ARAP for comparison (bench/cgal, Debian's libcgal-dev and libeigen3-dev): only with
# -DELASTICA_BENCH_CGAL=ON; never linked into the engine, the CLI or Blender.
option(ELASTICA_BENCH_CGAL "Build bench/cgal against Debian's CGAL (comparison only)" OFF)
if(ELASTICA_BENCH_CGAL)
  enable_language(CXX)
  find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATH_SUFFIXES eigen3 REQUIRED)
  add_executable(elastica_cgal_arap ${CMAKE_CURRENT_SOURCE_DIR}/bench/cgal/cgal_arap.cpp)
  target_include_directories(elastica_cgal_arap PRIVATE ${EIGEN3_INCLUDE_DIR})
  target_compile_definitions(elastica_cgal_arap PRIVATE CGAL_EIGEN3_ENABLED NDEBUG)
  target_compile_options(elastica_cgal_arap PRIVATE -O2)
endif()

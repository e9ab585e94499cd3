cmake_minimum_required(VERSION 3.18)
project(snowdem LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SNOWDEM_NATIVE "Tune for the build machine (-march=native); never for distributed wheels" OFF)
option(SNOWDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# Eigen 3.4: a system install (Debian libeigen3-dev) first, else the headers shipped by
# the PyPI build requirement cmeel-eigen (installed under <site-packages>/cmeel.prefix).
find_package(Eigen3 3.4 QUIET CONFIG)
if(NOT Eigen3_FOUND)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
      "import os, sys; print(next(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))))"
    OUTPUT_VARIABLE SNOWDEM_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _cmeel_rc)
  if(_cmeel_rc EQUAL 0)
    list(APPEND CMAKE_PREFIX_PATH "${SNOWDEM_CMEEL_PREFIX}")
  endif()
  find_package(Eigen3 3.4 REQUIRED CONFIG)
endif()
message(STATUS "snowdem: Eigen ${Eigen3_VERSION} from ${Eigen3_DIR}")

find_package(OpenMP COMPONENTS CXX)

option(SNOWDEM_SIMD_BONDS "Vectorised bond kernels for SSE2, AVX2 and AVX-512, chosen at run time (x86-64, GCC or Clang)" ON)

file(GLOB SNOWDEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
list(FILTER SNOWDEM_SOURCES EXCLUDE REGEX "bond_simd_[a-z0-9_]+\\.cpp$")
set(_snowdem_simd OFF)
if(SNOWDEM_SIMD_BONDS AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_snowdem_simd ON)
  set(_simd_dir ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  list(APPEND SNOWDEM_SOURCES ${_simd_dir}/bond_simd_sse2.cpp ${_simd_dir}/bond_simd_sse2_ahead.cpp ${_simd_dir}/bond_simd_avx2.cpp
       ${_simd_dir}/bond_simd_avx512.cpp)
  # Only these files get the wider instruction sets, and they are called only after a CPU check
  # (bond_forces.cpp), so the module still runs on any x86-64. No FMA contraction: the lanes must
  # round like the scalar kernel. Outside LTO, so nothing from them is merged into portable code.
  set(_simd_common -ffp-contract=off -fno-lto)
  set_source_files_properties(${_simd_dir}/bond_simd_sse2.cpp ${_simd_dir}/bond_simd_sse2_ahead.cpp PROPERTIES COMPILE_OPTIONS "${_simd_common}")
  set_source_files_properties(${_simd_dir}/bond_simd_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;${_simd_common}")
  set_source_files_properties(${_simd_dir}/bond_simd_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;${_simd_common}")
endif()
pybind11_add_module(_core MODULE ${SNOWDEM_SOURCES} cpp/bindings/module.cpp)
if(_snowdem_simd)
  target_compile_definitions(_core PRIVATE SNOWDEM_SIMD_BONDS=1)
endif()
target_include_directories(_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(_core PRIVATE Eigen3::Eigen)
target_compile_definitions(_core PRIVATE SNOWDEM_VERSION="${SKBUILD_PROJECT_VERSION}")
if(OpenMP_CXX_FOUND)
  target_link_libraries(_core PRIVATE OpenMP::OpenMP_CXX)
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(_core PRIVATE $<$<CONFIG:Release>:-O3> -Wall -Wextra -fno-math-errno)
  if(SNOWDEM_NATIVE)
    target_compile_options(_core PRIVATE -march=native)
  endif()
  if(SNOWDEM_SANITIZE)
    target_compile_options(_core PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -g)
    target_link_options(_core PRIVATE -fsanitize=address,undefined)
  endif()
endif()
# Recorded in every result so a number can be traced to the build that made it: compiler,
# build type, switches, the flags of the compile line, and the git revision of the sources
# at configure time (the run-time revision is recorded too, see snowdem/_provenance.py).
string(TOUPPER "${CMAKE_BUILD_TYPE}" _snowdem_bt)
set(_snowdem_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_snowdem_bt}} -std=c++${CMAKE_CXX_STANDARD}")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  if(_snowdem_bt STREQUAL "RELEASE")
    string(APPEND _snowdem_flags " -O3")
  endif()
  string(APPEND _snowdem_flags " -Wall -Wextra -fno-math-errno")
  if(SNOWDEM_NATIVE)
    string(APPEND _snowdem_flags " -march=native")
  endif()
  if(SNOWDEM_SANITIZE)
    string(APPEND _snowdem_flags " -fsanitize=address,undefined -fno-omit-frame-pointer -g")
  endif()
endif()
if(OpenMP_CXX_FOUND)
  string(APPEND _snowdem_flags " ${OpenMP_CXX_FLAGS}")
endif()
string(STRIP "${_snowdem_flags}" _snowdem_flags)
string(REGEX REPLACE "  +" " " _snowdem_flags "${_snowdem_flags}")
set(_snowdem_git "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${CMAKE_CURRENT_SOURCE_DIR}" rev-parse HEAD
                  OUTPUT_VARIABLE _snowdem_git_out OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
                  RESULT_VARIABLE _snowdem_git_rc)
  if(_snowdem_git_rc EQUAL 0)
    set(_snowdem_git "${_snowdem_git_out}")
  endif()
endif()
target_compile_definitions(_core PRIVATE
  SNOWDEM_BUILD_INFO="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE} native=${SNOWDEM_NATIVE} simd_bonds=${_snowdem_simd} openmp=${OpenMP_CXX_FOUND} sanitize=${SNOWDEM_SANITIZE}"
  SNOWDEM_COMPILER_FLAGS="${_snowdem_flags}"
  SNOWDEM_GIT_REVISION="${_snowdem_git}")

install(TARGETS _core LIBRARY DESTINATION .)
# The literature measurements (validation/data) ship with the package for snowdem.literature.
install(DIRECTORY validation/data/ DESTINATION literature_data FILES_MATCHING PATTERN "*.csv" PATTERN "*.md")

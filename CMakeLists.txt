cmake_minimum_required(VERSION 3.18)
project(slamlens LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)

# Eigen comes from the cmeel-eigen wheel in pip's build environment (see DESIGN.md, Build);
# a system Eigen found by CMake works as well.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import cmeel, os; print(os.path.join(os.path.dirname(os.path.dirname(cmeel.__file__)), 'cmeel.prefix'))"
  OUTPUT_VARIABLE SLAMLENS_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(SLAMLENS_CMEEL_PREFIX)
  list(APPEND CMAKE_PREFIX_PATH "${SLAMLENS_CMEEL_PREFIX}")
endif()
find_package(Eigen3 3.4 CONFIG REQUIRED)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(nanobind CONFIG REQUIRED)

# The C++ core: one folder per layer of DESIGN.md (lie, manifold, cost, models, solve, estimators, sim).
file(GLOB_RECURSE SLAMLENS_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cpp/slamlens/*.cpp")
add_library(slamlens_core STATIC ${SLAMLENS_CORE_SOURCES})
target_include_directories(slamlens_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/cpp")
target_link_libraries(slamlens_core PUBLIC Eigen3::Eigen)
target_compile_options(slamlens_core PRIVATE -Wall -Wextra)
# The renderer's kernel (cpp/slamlens/sim/render_kernels.hpp) in two copies, chosen at run time: the build's own
# flags and, on x86-64, AVX2. Neither contracts multiply-adds, so both compute the same bits.
set(SLAMLENS_SIM_KERNELS "${CMAKE_CURRENT_SOURCE_DIR}/cpp/slamlens/sim/render_kernel_baseline.cpp"
                         "${CMAKE_CURRENT_SOURCE_DIR}/cpp/slamlens/sim/render_kernel_wide.cpp")
set_source_files_properties(${SLAMLENS_SIM_KERNELS} PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/cpp/slamlens/sim/render_kernel_wide.cpp"
                              PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-mavx2")
endif()
# Opt-in: code for this machine's CPU (AVX2/FMA where present). Off by default so wheels run on any x86-64;
# build with `SLAMLENS_NATIVE=1 make install` (Makefile) or `pip install . -Ccmake.define.SLAMLENS_NATIVE=ON`.
option(SLAMLENS_NATIVE "Compile the C++ core with -march=native (not portable)" OFF)
if(SLAMLENS_NATIVE)
  target_compile_options(slamlens_core PUBLIC -march=native)
endif()

# One Python module; each layer binds itself in its own file (cpp/bindings/bind_<layer>.cpp).
file(GLOB SLAMLENS_BINDING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cpp/bindings/*.cpp")
nanobind_add_module(_core NB_STATIC ${SLAMLENS_BINDING_SOURCES})
target_link_libraries(_core PRIVATE slamlens_core)

install(TARGETS _core LIBRARY DESTINATION slamlens)

# C++ unit tests of the core (cpp/tests, doctest): what binding-level tests cannot reach -- error paths and the
# hot path's allocations. Built when doctest's header is found (Debian: doctest-dev, which `make test` installs
# if missing) and run by `make test` before pytest; not installed.
find_path(SLAMLENS_DOCTEST_INCLUDE_DIR doctest/doctest.h)
if(SLAMLENS_DOCTEST_INCLUDE_DIR)
  file(GLOB SLAMLENS_CPP_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cpp/tests/*.cpp")
  add_executable(slamlens_cpp_tests ${SLAMLENS_CPP_TEST_SOURCES})
  target_include_directories(slamlens_cpp_tests PRIVATE "${SLAMLENS_DOCTEST_INCLUDE_DIR}")
  target_link_libraries(slamlens_cpp_tests PRIVATE slamlens_core)
  target_compile_options(slamlens_cpp_tests PRIVATE -Wall -Wextra)
endif()

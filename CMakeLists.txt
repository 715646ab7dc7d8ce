cmake_minimum_required(VERSION 3.20)
project(machtex VERSION 0.1.0 LANGUAGES CXX)

# machtex: texture-space baker and lightweight runtime for view-dependent texture mapping with
# frequency-dependent interpolation (Watson, O'Brien, Wright). See README.md for the layout
# and the method.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MACHTEX_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MACHTEX_BUILD_BENCHMARKS "Build the Google Benchmark programs (never run by CTest)" ON)
option(MACHTEX_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MACHTEX_NATIVE "Optimise for the build machine's CPU (-march=native)" OFF)
option(MACHTEX_FUZZ "Build the libFuzzer targets of tests/fuzz/ (clang), everything with ASan + UBSan" OFF)
option(MACHTEX_WERROR "Treat compiler warnings as errors (CI's GCC build: scripts/setup.sh test)" OFF)

if(MACHTEX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MACHTEX_FUZZ)
  # Every library the targets link is instrumented for coverage (fuzzer-no-link); only the
  # targets themselves link libFuzzer's main (tests/fuzz/CMakeLists.txt). scripts/fuzz.sh.
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MACHTEX_FUZZ needs clang for libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  if(MACHTEX_SANITIZE)
    message(FATAL_ERROR "MACHTEX_FUZZ brings its own sanitizers: leave MACHTEX_SANITIZE off")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MACHTEX_NATIVE)
  add_compile_options(-march=native)
endif()
# Unused parameters stay allowed: interface overrides and callbacks name what they are given.
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(MACHTEX_WERROR)
  add_compile_options(-Werror)
endif()

include(GNUInstallDirs)  # `cmake --install`: bin/, lib/, include/machtex/, lib/cmake/machtex/
if(NOT DEFINED CMAKE_INSTALL_RPATH)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")  # installed tools find lib/
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(MachtexDependencies)

add_subdirectory(runtime)
add_subdirectory(geometry)
add_subdirectory(atlas)
add_subdirectory(bake)
add_subdirectory(python)  # the Python module, when pybind11 and numpy are found

# `cmake --install` puts machtex::runtime's package in place (runtime/CMakeLists.txt) and the
# tools (bake/cli, runtime/io); when machtex's libraries are shared (cmake/MachtexDependencies.cmake
# says why they are), the tools load these from lib/ too.
foreach(_lib machtex_runtime_io machtex_geometry machtex_atlas machtex_bake machtex_cameras
        machtex_synth machtex_eval)
  get_target_property(_type ${_lib} TYPE)
  if(_type STREQUAL "SHARED_LIBRARY")
    install(TARGETS ${_lib} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  endif()
endforeach()
if(TARGET machtex_image_oiio)  # the image plugin, beside libmachtex_runtime_io.so (runtime/io)
  install(TARGETS machtex_image_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()

if(MACHTEX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)  # with tests/fuzz
elseif(MACHTEX_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

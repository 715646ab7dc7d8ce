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

if(MACHTEX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MACHTEX_NATIVE)
  add_compile_options(-march=native)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(MachtexDependencies)

add_subdirectory(runtime)
add_subdirectory(geometry)
add_subdirectory(atlas)
add_subdirectory(bake)

if(MACHTEX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The embedding example as a project of its own, linked to machtex::runtime alone, found one of
# two ways (docs/embedding.md "Embedding the runtime"):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/machtex/is/installed   # find_package(machtex)
#   cmake -S . -B build -DMACHTEX_SOURCE_DIR=/path/to/machtex             # add_subdirectory(runtime)
cmake_minimum_required(VERSION 3.20)
project(machtex_embed LANGUAGES CXX)

set(MACHTEX_SOURCE_DIR "" CACHE PATH
    "A machtex checkout to build the runtime from (add_subdirectory); empty: find_package(machtex)")
if(MACHTEX_SOURCE_DIR)
  # Needs nothing but GLM; EXCLUDE_FROM_ALL builds only what the example links.
  add_subdirectory(${MACHTEX_SOURCE_DIR}/runtime ${CMAKE_CURRENT_BINARY_DIR}/machtex-runtime
                   EXCLUDE_FROM_ALL)
else()
  find_package(machtex 0.1 REQUIRED)
endif()

add_executable(machtex-embed main.cpp)
target_link_libraries(machtex-embed PRIVATE machtex::runtime)

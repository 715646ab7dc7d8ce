# machtex_runtime: the core runtime, built with GLM and the C++ standard library alone (it ships
# inside players). The camera JSON, image files and the machtex-play player are runtime/io/.
#
# This file works two ways: inside the machtex build, and as add_subdirectory(<machtex>/runtime)
# of another project, which then needs nothing but GLM (README, "Embedding the runtime"). Outside
# machtex it finds GLM and threads itself, builds runtime/io only when MACHTEX_RUNTIME_IO is ON
# (it needs nlohmann-json, OpenImageIO and CLI11).

# Headers include each other as "runtime/...": the include root is this folder's parent.
get_filename_component(MACHTEX_ROOT_DIR "${CMAKE_CURRENT_SOURCE_DIR}" DIRECTORY)
if(PROJECT_SOURCE_DIR STREQUAL MACHTEX_ROOT_DIR)
  set(MACHTEX_RUNTIME_STANDALONE OFF)
else()
  set(MACHTEX_RUNTIME_STANDALONE ON)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/MachtexRuntimeDependencies.cmake)

set(MACHTEX_RUNTIME_SOURCES
  asset.cpp
  blend.cpp
  camera.cpp
  file_util.cpp
  hole_fill.cpp
  image.cpp
  log.cpp
  parallel.cpp
  playback.cpp
  rasterizer.cpp
  seam_filter.cpp
  seams.cpp
)
add_library(machtex_runtime ${MACHTEX_RUNTIME_SOURCES})
add_library(machtex::runtime ALIAS machtex_runtime)
target_include_directories(machtex_runtime PUBLIC ${MACHTEX_ROOT_DIR})
target_link_libraries(machtex_runtime PUBLIC glm::glm Threads::Threads)
target_compile_features(machtex_runtime PUBLIC cxx_std_17)

# The dependency wall: the core runtime links GLM and threads, nothing else. (The CTest test
# runtime_builds_with_glm_alone also compiles and links its sources without any other library.)
get_target_property(_machtex_runtime_links machtex_runtime LINK_LIBRARIES)
foreach(_lib IN LISTS _machtex_runtime_links)
  if(NOT _lib MATCHES "^(glm::glm|Threads::Threads)$")
    message(FATAL_ERROR "machtex_runtime must link GLM and the standard library only, not ${_lib}")
  endif()
endforeach()
set(MACHTEX_RUNTIME_SOURCE_PATHS "")
foreach(_src IN LISTS MACHTEX_RUNTIME_SOURCES)
  list(APPEND MACHTEX_RUNTIME_SOURCE_PATHS "${CMAKE_CURRENT_SOURCE_DIR}/${_src}")
endforeach()
set(MACHTEX_RUNTIME_SOURCE_PATHS "${MACHTEX_RUNTIME_SOURCE_PATHS}" PARENT_SCOPE)
set(MACHTEX_RUNTIME_BINARY_DIR "${CMAKE_CURRENT_BINARY_DIR}")  # where machtex-play lands

if(MACHTEX_RUNTIME_STANDALONE)
  option(MACHTEX_RUNTIME_IO "Also build runtime/io: camera JSON, image files, machtex-play" OFF)
  if(MACHTEX_RUNTIME_IO)
    add_subdirectory(io)
  endif()
  return()
endif()
add_subdirectory(io)

# machtex_runtime: the core runtime, built with GLM and the C++ standard library alone (it ships
# inside players). The camera JSON, image files and the machtex-play player are runtime/io/.
#
# This file works two ways: inside the machtex build, and as add_subdirectory(<machtex>/runtime)
# of another project, which then needs nothing but GLM (docs/embedding.md "Embedding the runtime"). Outside
# machtex it finds GLM and threads itself, builds runtime/io only when MACHTEX_RUNTIME_IO is ON
# (it needs nlohmann-json, OpenImageIO and CLI11) and installs nothing.

# Headers include each other as "runtime/...": the include root is this folder's parent.
get_filename_component(MACHTEX_ROOT_DIR "${CMAKE_CURRENT_SOURCE_DIR}" DIRECTORY)
if(PROJECT_SOURCE_DIR STREQUAL MACHTEX_ROOT_DIR)
  set(MACHTEX_RUNTIME_STANDALONE OFF)
else()
  set(MACHTEX_RUNTIME_STANDALONE ON)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/MachtexRuntimeDependencies.cmake)
include(GNUInstallDirs)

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
  relief.cpp
  seam_filter.cpp
  seams.cpp
  tm_strategy.cpp
  voxel_index.cpp
)
# Every header of this folder is public (private helpers live in the .cpp files or detail/, which
# is not installed); the install test checks that this list is runtime/*.h.
set(MACHTEX_RUNTIME_PUBLIC_HEADERS
  asset.h
  blend.h
  camera.h
  check.h
  file_util.h
  hole_fill.h
  image.h
  log.h
  parallel.h
  playback.h
  progress.h
  rasterizer.h
  relief.h
  sample_codec.h
  seam_filter.h
  seams.h
  status.h
  timing.h
  tm_strategy.h
  voxel_index.h
)
add_library(machtex_runtime ${MACHTEX_RUNTIME_SOURCES})
add_library(machtex::runtime ALIAS machtex_runtime)
# The relief march's AVX-512 kernel repeats the scalar march's arithmetic lane by lane; without
# contraction neither becomes a fused multiply-add, so both give the same bits on every build
# (and the browser player's march the same as either).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(relief.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
endif()
set_target_properties(machtex_runtime PROPERTIES EXPORT_NAME runtime)  # machtex::runtime when installed
target_include_directories(machtex_runtime PUBLIC
  $<BUILD_INTERFACE:${MACHTEX_ROOT_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/machtex>)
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

# `cmake --install`: the library, its headers under include/machtex/runtime/ (so that
# #include "runtime/asset.h" keeps working with include/machtex on the include path), the asset
# format's specification, and the package config exporting machtex::runtime for
# find_package(machtex). The tools install themselves (bake/cli, runtime/io).
include(CMakePackageConfigHelpers)
set(MACHTEX_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/machtex)
install(TARGETS machtex_runtime EXPORT machtexTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${MACHTEX_RUNTIME_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/machtex/runtime)
install(FILES ASSET_FORMAT.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(EXPORT machtexTargets NAMESPACE machtex:: DESTINATION ${MACHTEX_PACKAGE_DIR})
configure_package_config_file(cmake/machtexConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/machtexConfig.cmake
  INSTALL_DESTINATION ${MACHTEX_PACKAGE_DIR})
# 0.x: a minor version may change the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/machtexConfigVersion.cmake
  VERSION ${machtex_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/machtexConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/machtexConfigVersion.cmake
  DESTINATION ${MACHTEX_PACKAGE_DIR})

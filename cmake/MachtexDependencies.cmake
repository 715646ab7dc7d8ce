# Third-party dependencies, each found once here and wrapped in an imported target, so that module
# CMakeLists only name targets. Every package comes from Debian (scripts/install-deps.sh).
#
# Debian quirks worked around (see docs/building.md "Building"):
# - OpenImageIO's CMake config names an OpenCV include folder that is not installed: use its
#   pkg-config file instead.
# - OpenSubdiv's CMake config points at static libraries the package does not ship: find the
#   shared osdCPU library and the headers directly.
# - OpenVDB ships its FindOpenVDB.cmake in its own cmake folder (added to CMAKE_MODULE_PATH); it
#   needs Boost iostreams. It also sets BUILD_SHARED_LIBS ON (for Boost's sake) in this scope, so
#   machtex's own libraries are built shared.

# GLM and threads, the core runtime's only dependencies: found the way runtime/ finds them when
# another project adds it as a subdirectory.
include(${PROJECT_SOURCE_DIR}/runtime/cmake/MachtexRuntimeDependencies.cmake)

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# OpenMesh 9: imported targets OpenMeshCore (and OpenMeshTools).
find_package(OpenMesh REQUIRED CONFIG)

find_library(MACHTEX_OSD_CPU_LIBRARY osdCPU REQUIRED)
find_path(MACHTEX_OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)
if(NOT TARGET machtex::opensubdiv)
  add_library(machtex::opensubdiv UNKNOWN IMPORTED)
  set_target_properties(machtex::opensubdiv PROPERTIES
    IMPORTED_LOCATION ${MACHTEX_OSD_CPU_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${MACHTEX_OSD_INCLUDE_DIR})
endif()

find_path(MACHTEX_OPENVDB_CMAKE_DIR FindOpenVDB.cmake
  PATHS /usr/lib/x86_64-linux-gnu/cmake/OpenVDB /usr/lib/cmake/OpenVDB /usr/local/lib/cmake/OpenVDB
  PATH_SUFFIXES cmake/OpenVDB REQUIRED)
list(APPEND CMAKE_MODULE_PATH ${MACHTEX_OPENVDB_CMAKE_DIR})
find_package(Boost REQUIRED COMPONENTS iostreams)
find_package(OpenVDB REQUIRED)

find_package(ZLIB REQUIRED)  # PNG data images of the glTF export (runtime/io/png_data.h)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

if(MACHTEX_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(MACHTEX_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

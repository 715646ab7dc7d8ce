# Third-party dependencies, each found once here and wrapped in an imported target, so that module
# CMakeLists only name targets. Every package comes from Debian (scripts/install-deps.sh).
#
# Debian quirks worked around (see README "Building"):
# - OpenImageIO's CMake config names an OpenCV include folder that is not installed: use its
#   pkg-config file instead.

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
if(NOT TARGET glm::glm)
  add_library(glm::glm INTERFACE IMPORTED)
  target_include_directories(glm::glm INTERFACE ${GLM_INCLUDE_DIRS})
endif()

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

if(MACHTEX_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(MACHTEX_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

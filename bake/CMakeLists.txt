# machtex_bake: photo loading, camera importers, the frequency split, visibility and sampling,
# the asset writer's caller, synthetic capture, the visual hull's silhouettes, evaluation and
# metrics. machtex: the offline command-line tool (main.cpp and one cli_<command>.cpp per
# command). Sources are found by name.
file(GLOB _bake_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(_tool_sources ${_bake_sources})
list(FILTER _bake_sources EXCLUDE REGEX "/(main|cli_[a-z_]+)\\.cpp$")
list(FILTER _tool_sources INCLUDE REGEX "/(main|cli_[a-z_]+)\\.cpp$")
list(FILTER _bake_sources EXCLUDE REGEX "/image_io\\.cpp$")

# machtex_image_io: image files through OpenImageIO (bake/image_io.h), its own small library so
# that the player can write its frames without linking the baker.
add_library(machtex_image_io image_io.cpp)
add_library(machtex::image_io ALIAS machtex_image_io)
target_link_libraries(machtex_image_io PUBLIC machtex_runtime PRIVATE PkgConfig::OIIO)

add_library(machtex_bake ${_bake_sources})
add_library(machtex::bake ALIAS machtex_bake)
target_link_libraries(machtex_bake
  PUBLIC machtex_atlas machtex_geometry machtex_runtime machtex_runtime_io machtex_image_io TBB::tbb
  PRIVATE PkgConfig::OIIO nlohmann_json::nlohmann_json)

add_executable(machtex ${_tool_sources})
target_link_libraries(machtex PRIVATE machtex_bake CLI11::CLI11 nlohmann_json::nlohmann_json)

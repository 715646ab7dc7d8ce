# machtex_bake: photo loading, the frequency split, visibility and sampling, the asset writer's
# caller, synthetic capture, evaluation and metrics. machtex: the offline command-line tool.
add_library(machtex_bake
  baker.cpp
  capture.cpp
  crossfade.cpp
  demo.cpp
  frequency_split.cpp
  image_filters.cpp
  metrics.cpp
  photos.cpp
  pipeline.cpp
  proxy_io.cpp
  plot.cpp
  texel_size.cpp
)
add_library(machtex::bake ALIAS machtex_bake)
target_link_libraries(machtex_bake
  PUBLIC machtex_atlas machtex_geometry machtex_runtime machtex_runtime_io TBB::tbb
  PRIVATE PkgConfig::OIIO nlohmann_json::nlohmann_json)

add_executable(machtex
  main.cpp
  cli_atlas.cpp
  cli_bake.cpp
  cli_capture.cpp
  cli_crossfade.cpp
  cli_demo.cpp
  cli_render.cpp
  cli_split.cpp
)
target_link_libraries(machtex PRIVATE machtex_bake CLI11::CLI11 nlohmann_json::nlohmann_json)

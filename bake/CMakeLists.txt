# machtex_bake: the baker: photo loading and masks, silhouettes, the frequency split and its
# filters, visibility and sampling (in memory, streamed and sharded), the pipeline from a proxy to
# an asset, part files and the merge of a sharded bake.
add_library(machtex_bake
  baker.cpp
  baker_streamed.cpp
  frequency_split.cpp
  image_filters.cpp
  photo_cache.cpp
  photos.cpp
  part_file.cpp
  pipeline.cpp
  relief.cpp
  sharded.cpp
  silhouette.cpp
)
add_library(machtex::bake ALIAS machtex_bake)
target_link_libraries(machtex_bake
  PUBLIC machtex_atlas machtex_geometry machtex_runtime machtex_runtime_io TBB::tbb
  PRIVATE nlohmann_json::nlohmann_json)
# The version recorded in every asset's bake options and in the parts of a sharded bake.
target_compile_definitions(machtex_bake PRIVATE MACHTEX_VERSION="${PROJECT_VERSION}")

add_subdirectory(cameras)
add_subdirectory(synth)
add_subdirectory(eval)
add_subdirectory(cli)

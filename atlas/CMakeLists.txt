# machtex_atlas: charts, parameterisation, packing, texel rasterisation (texel -> surface
# samples), the seam map, the texel size derived from the photos.
add_library(machtex_atlas
  atlas.cpp
  atlas_stats.cpp
  clean.cpp
  pack.cpp
  parameterize.cpp
  seam_map.cpp
  segment.cpp
  texel_size.cpp
  volume_atlas.cpp
)
add_library(machtex::atlas ALIAS machtex_atlas)
target_link_libraries(machtex_atlas
  PUBLIC machtex_geometry machtex_runtime
  PRIVATE Eigen3::Eigen TBB::tbb)

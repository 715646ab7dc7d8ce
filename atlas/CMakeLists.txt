# machtex_atlas: texel grid over the proxy, texel -> surface samples (and later charts,
# parameterisation, packing, the seam map).
add_library(machtex_atlas
  atlas.cpp
)
add_library(machtex::atlas ALIAS machtex_atlas)
target_link_libraries(machtex_atlas PUBLIC machtex_geometry machtex_runtime)

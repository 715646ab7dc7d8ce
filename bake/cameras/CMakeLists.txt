# machtex_cameras: importers and writers of foreign camera formats (COLMAP, NeRF, Bundler,
# Middlebury) and the detection that picks one for a file.
add_library(machtex_cameras
  formats.cpp
  import.cpp
)
add_library(machtex::cameras ALIAS machtex_cameras)
target_link_libraries(machtex_cameras PUBLIC machtex_runtime machtex_runtime_io)

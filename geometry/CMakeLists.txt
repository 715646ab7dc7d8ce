# machtex_geometry: the proxy mesh type, loaders, the Embree ray scene, procedural demo scenes.
add_library(machtex_geometry
  facade.cpp
  mesh.cpp
  obj_io.cpp
  ray_scene.cpp
)
add_library(machtex::geometry ALIAS machtex_geometry)
target_link_libraries(machtex_geometry
  PUBLIC machtex_runtime
  PRIVATE embree)

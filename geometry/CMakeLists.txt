# machtex_geometry: the proxy mesh type, loaders and converters (OpenMesh formats, OpenSubdiv
# refinement, OpenVDB level sets and meshing, the visual hull, proxy files of every kind), the
# Embree ray scene, procedural demo scenes. Third-party types stay behind its headers
# (README, "Layout"), so every third-party library is linked privately.
add_library(machtex_geometry
  decimate.cpp
  facade.cpp
  mesh.cpp
  mesh_io.cpp
  obj_io.cpp
  proxy_io.cpp
  ray_scene.cpp
  subdiv.cpp
  visual_hull.cpp
  volume.cpp
)
add_library(machtex::geometry ALIAS machtex_geometry)
target_link_libraries(machtex_geometry
  PUBLIC machtex_runtime
  PRIVATE machtex_runtime_io embree OpenMeshCore OpenMeshTools machtex::opensubdiv OpenVDB::openvdb Boost::iostreams TBB::tbb)

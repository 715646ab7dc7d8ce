# machtex_geometry: the proxy mesh type, loaders and converters (OpenMesh formats, OpenSubdiv
# refinement, OpenVDB level sets and meshing, the visual hull), the Embree ray scene, procedural
# demo scenes. Sources: every .cpp in this folder. Third-party types stay behind its headers
# (DESIGN.md), so every third-party library is linked privately.
file(GLOB _geometry_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(machtex_geometry ${_geometry_sources})
add_library(machtex::geometry ALIAS machtex_geometry)
target_link_libraries(machtex_geometry
  PUBLIC machtex_runtime
  PRIVATE embree OpenMeshCore machtex::opensubdiv OpenVDB::openvdb Boost::iostreams TBB::tbb)

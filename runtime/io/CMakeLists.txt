# machtex_runtime_io: the runtime's file formats outside the asset: the project's camera JSON
# (nlohmann-json), image files (OpenImageIO, the only user of it in the project; no OIIO type
# appears in image_io.h), PNG data images (zlib), the glTF export (runtime/web/EXTENSION.md) and
# OBJ meshes (the tokeniser the geometry's readers share, and the meshes a player draws).
# machtex-play: the player.

# Found here when runtime/ is a subdirectory of another project that asked for runtime/io
# (MACHTEX_RUNTIME_IO); the machtex build found them in cmake/MachtexDependencies.cmake.
if(NOT TARGET nlohmann_json::nlohmann_json)
  find_package(nlohmann_json 3 REQUIRED)
endif()
if(NOT TARGET CLI11::CLI11)
  find_package(CLI11 REQUIRED)
endif()
if(NOT TARGET ZLIB::ZLIB)
  find_package(ZLIB REQUIRED)
endif()
if(NOT TARGET PkgConfig::OIIO)  # OpenImageIO through pkg-config: see MachtexDependencies.cmake
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
endif()

add_library(machtex_runtime_io
  camera_json.cpp
  draw_mesh.cpp
  gltf_export.cpp
  image_io.cpp
  obj_parse.cpp
  png_data.cpp
)
add_library(machtex::runtime_io ALIAS machtex_runtime_io)
target_link_libraries(machtex_runtime_io
  PUBLIC machtex_runtime
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB)

# Image files through OpenImageIO in a module loaded on the first image read or write
# (detail/image_plugin.h says why), built beside libmachtex_runtime_io.so, where image_io.cpp
# looks for it. A static runtime_io links it in instead.
if(NOT TARGET TBB::tbb)
  find_package(TBB REQUIRED)
endif()
get_target_property(_runtime_io_type machtex_runtime_io TYPE)
if(_runtime_io_type STREQUAL "SHARED_LIBRARY")
  add_library(machtex_image_oiio MODULE image_oiio.cpp)
  target_link_libraries(machtex_image_oiio PRIVATE machtex_runtime PkgConfig::OIIO TBB::tbb)
  target_link_libraries(machtex_runtime_io PRIVATE ${CMAKE_DL_LIBS})
  add_dependencies(machtex_runtime_io machtex_image_oiio)
else()
  target_sources(machtex_runtime_io PRIVATE image_oiio.cpp)
  target_compile_definitions(machtex_runtime_io PRIVATE MACHTEX_IMAGE_OIIO_LINKED)
  target_link_libraries(machtex_runtime_io PRIVATE PkgConfig::OIIO TBB::tbb)
endif()

add_executable(machtex-play player_main.cpp)
target_link_libraries(machtex-play PRIVATE machtex_runtime machtex_runtime_io CLI11::CLI11)
# Where the README says it is: build/runtime/machtex-play.
set_target_properties(machtex-play PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${MACHTEX_RUNTIME_BINARY_DIR})
if(NOT MACHTEX_RUNTIME_STANDALONE)
  install(TARGETS machtex-play RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

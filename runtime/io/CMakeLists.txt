# machtex_runtime_io: the runtime's file formats outside the asset: the project's camera JSON
# (nlohmann-json) and image files (OpenImageIO, the only user of it in the project; no OIIO type
# appears in image_io.h). machtex-play: the player.

add_library(machtex_runtime_io
  camera_json.cpp
  image_io.cpp
)
add_library(machtex::runtime_io ALIAS machtex_runtime_io)
target_link_libraries(machtex_runtime_io
  PUBLIC machtex_runtime
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::OIIO)

add_executable(machtex-play player_main.cpp)
target_link_libraries(machtex-play PRIVATE machtex_runtime machtex_runtime_io CLI11::CLI11)
# Where the README says it is: build/runtime/machtex-play.
set_target_properties(machtex-play PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/runtime)

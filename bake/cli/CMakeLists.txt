# machtex: the offline command-line tool, main.cpp and one file per command (commands.h).
add_executable(machtex
  main.cpp
  atlas.cpp
  bake.cpp
  bake_flags.cpp
  cameras.cpp
  capture.cpp
  crossfade.cpp
  demo.cpp
  eval.cpp
  hull.cpp
  info.cpp
  proxy_flags.cpp
  render.cpp
  split.cpp
)
target_link_libraries(machtex PRIVATE
  machtex_eval machtex_synth machtex_cameras machtex_bake CLI11::CLI11 nlohmann_json::nlohmann_json)
# Where the README says it is: build/bake/machtex.
set_target_properties(machtex PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bake)
install(TARGETS machtex RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

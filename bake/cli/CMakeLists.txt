# machtex: the offline command-line tool, main.cpp and one file per command (commands.h).

# The browser player's files (runtime/web/FILES), embedded for `machtex export`.
set(_web ${PROJECT_SOURCE_DIR}/runtime/web)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_web}/FILES)
file(STRINGS ${_web}/FILES _web_lines)
set(_web_files "")
foreach(_line IN LISTS _web_lines)
  string(STRIP "${_line}" _path)
  if(NOT _path STREQUAL "" AND NOT _path MATCHES "^#")
    list(APPEND _web_files ${_web}/${_path})
  endif()
endforeach()
set(_web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_player_files.cpp)
add_custom_command(OUTPUT ${_web_cpp}
  COMMAND ${CMAKE_COMMAND} -DROOT=${_web} -DLIST=${_web}/FILES -DOUT=${_web_cpp}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${_web}/FILES ${_web_files} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding the browser player (runtime/web/FILES)")

add_executable(machtex
  main.cpp
  atlas.cpp
  bake.cpp
  bake_flags.cpp
  cameras.cpp
  capture.cpp
  cluster.cpp
  crossfade.cpp
  demo.cpp
  eval.cpp
  export.cpp
  hull.cpp
  info.cpp
  merge.cpp
  mesh.cpp
  proxy_flags.cpp
  relief_mesh.cpp
  render.cpp
  split.cpp
  ${_web_cpp}
)
target_link_libraries(machtex PRIVATE
  machtex_eval machtex_synth machtex_cameras machtex_bake CLI11::CLI11 nlohmann_json::nlohmann_json)
# Where the README says it is: build/bake/machtex.
set_target_properties(machtex PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bake)
install(TARGETS machtex RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

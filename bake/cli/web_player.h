#pragma once
// The browser player's files (runtime/web/FILES), embedded into the tool at build time
// (cmake/EmbedFiles.cmake), which `machtex export` writes beside the GLB.

#include <cstddef>
#include <vector>

namespace machtex::cli {

struct EmbeddedFile {
  const char* path;  // relative to the output folder, '/'-separated
  const unsigned char* data;
  size_t size;
};
const std::vector<EmbeddedFile>& web_player_files();

}  // namespace machtex::cli

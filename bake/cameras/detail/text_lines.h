#pragma once
// Line splitting shared by the text camera readers (bake/cameras/formats.cpp, import.cpp).

#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace machtex::detail {

// The lines of `text` with their 1-based numbers, '\r' stripped; lines whose first non-blank
// character is '#' are left out when skip_comments, blank lines unless keep_empty.
inline std::vector<std::pair<int, std::string>> text_lines(const std::string& text, bool keep_empty,
                                                           bool skip_comments) {
  std::vector<std::pair<int, std::string>> lines;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (skip_comments && first != std::string::npos && line[first] == '#') continue;
    if (first == std::string::npos && !keep_empty) continue;
    lines.emplace_back(number, line);
  }
  return lines;
}

}  // namespace machtex::detail

// Fuzz target: the project's camera JSON (runtime/io/camera_json.h, parse_camera_json), on the
// text of a whole file.

#include <cstdint>
#include <string>

#include "runtime/check.h"
#include "runtime/io/camera_json.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto set = machtex::parse_camera_json(text, "fuzz.json", "photos");
  machtex::fuzz::report(set.is_ok() ? "read " + std::to_string(set->cameras.size()) + " cameras" : set.message());
  if (!set.is_ok()) {
    MACHTEX_CHECK(!set.message().empty());
    return 0;
  }
  MACHTEX_CHECK(!set->cameras.empty());
  for (const machtex::Camera& c : set->cameras) MACHTEX_CHECK(machtex::validate(c).is_ok());
  return 0;
}

#pragma once
// Long stages report progress through this callback: `fraction` in [0, 1] of `stage` (a short,
// static label such as "sampling"). Returning false asks the stage to cancel; it then returns an
// error Status saying so. Only the command-line tools draw progress bars.

#include <functional>

namespace machtex {
using ProgressFn = std::function<bool(const char* stage, float fraction)>;
}  // namespace machtex

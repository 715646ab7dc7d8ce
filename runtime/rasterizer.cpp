#include "runtime/rasterizer.h"

// Implementation pending (issue 2).

#include "runtime/blend.h"

// Implementation pending (issue 2).

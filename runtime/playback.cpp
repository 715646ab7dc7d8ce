#include "runtime/playback.h"

// Implementation pending (issue 2).

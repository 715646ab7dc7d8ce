#include "atlas/charts.h"

// Implementation pending (issue 3).

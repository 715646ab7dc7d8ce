#include "atlas/atlas_stats.h"

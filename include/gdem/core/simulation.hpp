// gdem/core/simulation.hpp — forwarding header: the simulation lives in
// gdem/integrate/simulation.hpp.
#pragma once

#include "gdem/integrate/simulation.hpp"

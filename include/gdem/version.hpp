// gdem/version.hpp — library version.
#pragma once

#define GDEM_VERSION_MAJOR 0
#define GDEM_VERSION_MINOR 1
#define GDEM_VERSION_PATCH 0
#define GDEM_VERSION_STRING "0.1.0"

namespace gdem {
inline constexpr const char* version = GDEM_VERSION_STRING;
} // namespace gdem

// Fuzz target: gdem-run's configuration reader (INI file and command line, as main parses them).
// Input: INI text, then optionally a NUL byte and command-line arguments, one per line. Every
// input must parse or be refused with gdem::parameter_error.
#include "gdem_run/registry.hpp"

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const gdem_run::catalogue cat = gdem_run::make_catalogue();
  static const std::string ini = "/tmp/gdem_fuzz_config_" + std::to_string(getpid()) + ".ini";
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = text.find('\0');
  {
    std::ofstream os(ini, std::ios::binary | std::ios::trunc);
    os << text.substr(0, nul);
  }
  std::vector<std::string> args{"gdem-run", "--config=" + ini};
  if (nul != std::string::npos) {
    std::istringstream rest(text.substr(nul + 1));
    for (std::string a; std::getline(rest, a);)
      args.push_back(a);
  }
  std::vector<const char*> argv;
  for (const auto& a : args)
    argv.push_back(a.c_str());
  gdem_run::config c;
  std::ostringstream help;
  try {
    (void)gdem_run::parse(static_cast<int>(argv.size()), argv.data(), c, cat, help);
  } catch (const gdem::parameter_error&) {
  }
  return 0;
}

// Fuzz target: the checkpoint reader (io/checkpoint.hpp). Every input must be read or refused
// with gdem::parameter_error.
#include <gdem/io/checkpoint.hpp>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/gdem_fuzz_checkpoint_" + std::to_string(getpid());
  {
    std::ofstream os(path, std::ios::binary | std::ios::trunc);
    os.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    (void)gdem::io::read_checkpoint<double>(path);
  } catch (const gdem::parameter_error&) {
  }
  return 0;
}

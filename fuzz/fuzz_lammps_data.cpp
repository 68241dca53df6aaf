// Fuzz target: the LAMMPS data file reader (io/lammps_data.hpp). Every input must be read or
// refused with gdem::parameter_error.
#include <gdem/io/lammps_data.hpp>

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    (void)gdem::io::read_lammps_data<double>(in, "fuzz.data");
  } catch (const gdem::parameter_error&) {
  }
  return 0;
}

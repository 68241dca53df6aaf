find_package(benchmark REQUIRED)

add_executable(bench_policies bench_policies.cpp)
target_link_libraries(bench_policies PRIVATE gdem::gdem benchmark::benchmark gdem_build_flags)

# Macro benchmark (plain main): constant-volume shear throughput in LAMMPS's units.
add_executable(shear_throughput shear_throughput.cpp)
target_link_libraries(shear_throughput PRIVATE gdem::gdem gdem_build_flags)

# The core's attainable rates (plain main): copy/triad bandwidth and multiply-add peak.
add_executable(roofline roofline.cpp)
target_link_libraries(roofline PRIVATE gdem_build_flags)

find_package(benchmark REQUIRED)

add_executable(bench_contact bench_contact.cpp)
target_link_libraries(bench_contact PRIVATE gdem::gdem benchmark::benchmark gdem_build_flags)

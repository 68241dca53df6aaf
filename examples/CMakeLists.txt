function(gdem_add_example name dir)
  add_executable(${name} ${dir}/main.cpp)
  target_link_libraries(${name} PRIVATE gdem::gdem gdem_build_flags ${ARGN})
endfunction()

gdem_add_example(two_spheres 01_two_spheres)

find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
add_executable(gdem-run gdem_run/main.cpp gdem_run/dispatch_hooke.cpp
                        gdem_run/dispatch_frictionless.cpp gdem_run/dispatch_hertz_mindlin.cpp)
target_link_libraries(gdem-run PRIVATE gdem::gdem Boost::program_options gdem_build_flags)

# gdem-calibrate: power-law fits over many summary.json files (issue 4).
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
gdem_add_example(gdem-calibrate calibrate Boost::program_options)
gdem_add_example(custom_contact_law 06_custom_contact_law)
gdem_add_example(custom_ensemble 07_custom_ensemble)

function(gdem_add_example name dir)
  add_executable(${name} ${dir}/main.cpp)
  target_link_libraries(${name} PRIVATE gdem::gdem gdem_build_flags ${ARGN})
endfunction()

# The numbered tutorials: one program each, built from public headers only. Each has a smoke
# test at a small size (its command-line arguments), a few seconds.
function(gdem_add_tutorial dir)
  gdem_add_example(${dir} ${dir})
  if(GDEM_BUILD_TESTS)
    add_test(NAME example_${dir} COMMAND ${dir} ${ARGN})
    set_tests_properties(example_${dir} PROPERTIES TIMEOUT 300)
  endif()
endfunction()

gdem_add_example(two_spheres 01_two_spheres)
if(GDEM_BUILD_TESTS)
  add_test(NAME example_01_two_spheres COMMAND two_spheres)
endif()
gdem_add_tutorial(00_readme 200 20000)
gdem_add_tutorial(02_isotropic_compression 200 200000)
gdem_add_tutorial(03_stress_controlled_flow 200 30000)
gdem_add_tutorial(04_compare_ensembles 200 10000)
gdem_add_tutorial(05_compare_neighbour_strategies 300 100)

find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
add_executable(gdem-run gdem_run/main.cpp gdem_run/dispatch_hooke.cpp
                        gdem_run/dispatch_frictionless.cpp gdem_run/dispatch_hertz_mindlin.cpp)
target_link_libraries(gdem-run PRIVATE gdem::gdem Boost::program_options gdem_build_flags)

# gdem-calibrate: power-law fits over many summary.json files.
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
gdem_add_example(gdem-calibrate calibrate Boost::program_options)
gdem_add_example(custom_contact_law 06_custom_contact_law)
gdem_add_example(custom_ensemble 07_custom_ensemble)

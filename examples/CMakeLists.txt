function(gdem_add_example name dir)
  add_executable(${name} ${dir}/main.cpp)
  target_link_libraries(${name} PRIVATE gdem::gdem gdem_build_flags ${ARGN})
endfunction()

gdem_add_example(two_spheres 01_two_spheres)

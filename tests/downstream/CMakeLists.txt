# A downstream project built against the installed package: find_package(gdem) + gdem::gdem.
# Besides its own check it builds every numbered example program (examples/NN_topic/main.cpp)
# that uses nothing but the installed headers and its own folder's files (06 and 07 define their
# law and ensemble in a header beside main.cpp): one that includes from elsewhere or uses the
# gdem-run driver is left out.
cmake_minimum_required(VERSION 3.25)
project(gdem_downstream LANGUAGES CXX)
find_package(gdem 0.1 REQUIRED)
add_executable(downstream_check main.cpp)
target_link_libraries(downstream_check PRIVATE gdem::gdem)

set(GDEM_EXAMPLES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../examples"
    CACHE PATH "folder of the numbered examples to build against the installed package")
file(GLOB example_sources "${GDEM_EXAMPLES_DIR}/[0-9][0-9]_*/main.cpp")
foreach(source IN LISTS example_sources)
  file(READ "${source}" text)
  get_filename_component(dir "${source}" DIRECTORY)
  string(REGEX MATCHALL "#include \"[^\"]+\"" locals "${text}")
  set(own_files_only TRUE)
  foreach(inc IN LISTS locals)
    string(REGEX REPLACE "#include \"([^\"]+)\"" "\\1" file "${inc}")
    if(file MATCHES "\\.\\." OR NOT EXISTS "${dir}/${file}")
      set(own_files_only FALSE)
    endif()
  endforeach()
  if(NOT own_files_only OR text MATCHES "gdem_run")
    continue()
  endif()
  get_filename_component(name "${dir}" NAME)
  add_executable(example_${name} "${source}")
  target_link_libraries(example_${name} PRIVATE gdem::gdem)
  list(APPEND built "${name}")
endforeach()
message(STATUS "gdem_downstream: examples built against the installed package: ${built}")

find_package(doctest REQUIRED)

# One doctest main shared by every test binary.
add_library(gdem_test_main OBJECT main.cpp)
target_link_libraries(gdem_test_main PUBLIC doctest::doctest gdem_build_flags)

# One binary per area; each area's sources are the *.cpp files of its folder.
function(gdem_add_test_area area)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${area} ${sources} $<TARGET_OBJECTS:gdem_test_main>)
  target_link_libraries(test_${area} PRIVATE gdem::gdem doctest::doctest gdem_build_flags)
  target_include_directories(test_${area} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME ${area} COMMAND test_${area})
  set_tests_properties(${area} PROPERTIES TIMEOUT 600)
endfunction()

gdem_add_test_area(core)
gdem_add_test_area(ensemble)
gdem_add_test_area(measure)
gdem_add_test_area(driver)

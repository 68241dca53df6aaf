cmake_minimum_required(VERSION 3.25)
project(gdem VERSION 0.1.0 DESCRIPTION "Header-only DEM of dense granular flow under controlled stress"
        LANGUAGES CXX)

option(GDEM_BUILD_TESTS "Build the doctest unit tests" ${PROJECT_IS_TOP_LEVEL})
option(GDEM_BUILD_EXAMPLES "Build the examples and the gdem-run driver" ${PROJECT_IS_TOP_LEVEL})
option(GDEM_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(GDEM_SANITIZE "Build tests and examples with AddressSanitizer + UBSan" OFF)
option(GDEM_SANITIZE_THREAD
       "Build tests with ThreadSanitizer (Clang with LLVM's OpenMP runtime and its Archer tool)" OFF)
option(GDEM_OPENMP "Enable OpenMP threads in the force loop" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)

# ---- the library: header-only INTERFACE target -------------------------------------------------
add_library(gdem INTERFACE)
add_library(gdem::gdem ALIAS gdem)
target_compile_features(gdem INTERFACE cxx_std_20)
target_include_directories(gdem INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gdem INTERFACE Eigen3::Eigen Boost::headers)
set(GDEM_WITH_OPENMP OFF)
if(GDEM_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    set(GDEM_WITH_OPENMP ON)
    target_link_libraries(gdem INTERFACE OpenMP::OpenMP_CXX)
  endif()
endif()

# ---- project-internal build settings (not exported) --------------------------------------------
add_library(gdem_build_flags INTERFACE)
target_compile_options(gdem_build_flags INTERFACE -Wall -Wextra -Wpedantic -Werror)
# The force loop evaluates contacts in batches that the compiler vectorises only if square roots
# need not set errno and selects may be computed speculatively (Clang's default; GCC needs
# -fno-trapping-math). Neither changes any result (IEEE arithmetic, no reassociation). gdem::gdem
# imposes no options on its users: the project's own binaries get these, and a user who wants the
# vectorised batches passes them too (docs/contact_laws.md); without them the same results come
# from scalar code.
target_compile_options(gdem_build_flags INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-fno-math-errno -fno-trapping-math>)
if(GDEM_SANITIZE AND GDEM_SANITIZE_THREAD)
  message(FATAL_ERROR "GDEM_SANITIZE and GDEM_SANITIZE_THREAD exclude each other: use two build trees")
endif()
if(GDEM_SANITIZE)
  target_compile_options(gdem_build_flags INTERFACE -fsanitize=address,undefined
                                                    -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(gdem_build_flags INTERFACE -fsanitize=address,undefined)
  # GCC 12 at -O1 with AddressSanitizer reports Eigen matrices built from Zero() as maybe
  # uninitialized (false positives); every other build keeps the warning as an error.
  target_compile_options(gdem_build_flags INTERFACE
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
# ThreadSanitizer sees OpenMP's barriers and tasks only through LLVM's OpenMP tool Archer
# (libarcher), which the runtime loads from OMP_TOOL_LIBRARIES; with GCC's libgomp, which is not
# instrumented, every barrier would be reported as a race. The tests get the variable from ctest.
if(GDEM_SANITIZE_THREAD)
  if(GDEM_WITH_OPENMP)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      message(FATAL_ERROR "GDEM_SANITIZE_THREAD with OpenMP needs Clang and LLVM's libomp "
                          "(-DCMAKE_CXX_COMPILER=clang++; Debian packages clang, libomp-dev), "
                          "or -DGDEM_OPENMP=OFF")
    endif()
    get_filename_component(gdem_clang_dir "${CMAKE_CXX_COMPILER}" REALPATH)
    get_filename_component(gdem_clang_dir "${gdem_clang_dir}" DIRECTORY)
    find_library(GDEM_ARCHER_LIBRARY NAMES archer HINTS "${gdem_clang_dir}/../lib")
    if(NOT GDEM_ARCHER_LIBRARY)
      message(FATAL_ERROR "GDEM_SANITIZE_THREAD: LLVM's OpenMP tool libarcher was not found "
                          "(Debian package libomp-dev of the same LLVM as ${CMAKE_CXX_COMPILER}); "
                          "set GDEM_ARCHER_LIBRARY to its path")
    endif()
  endif()
  target_compile_options(gdem_build_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(gdem_build_flags INTERFACE -fsanitize=thread)
endif()

if(GDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GDEM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(GDEM_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# ---- install and package export ----------------------------------------------------------------
install(TARGETS gdem EXPORT gdemTargets)
install(DIRECTORY include/gdem DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT gdemTargets NAMESPACE gdem:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/gdem)
configure_package_config_file(cmake/gdemConfig.cmake.in ${PROJECT_BINARY_DIR}/gdemConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/gdem)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/gdemConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/gdemConfig.cmake ${PROJECT_BINARY_DIR}/gdemConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/gdem)

# ---- programs on PATH after install: gdem-study and the drivers it runs --------------------------
install(PROGRAMS scripts/gdem-study DESTINATION ${CMAKE_INSTALL_BINDIR})
if(GDEM_BUILD_EXAMPLES)
  install(TARGETS gdem-run gdem-calibrate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# ---- API reference from the headers: the target `docs` (docs/Doxyfile, warnings are errors) ----
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  add_custom_target(docs
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/docs
    COMMAND ${CMAKE_COMMAND} -E env GDEM_DOXYGEN_OUT=${PROJECT_BINARY_DIR}/docs
            GDEM_VERSION=${PROJECT_VERSION} ${DOXYGEN_EXECUTABLE} docs/Doxyfile
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    COMMENT "API reference: ${PROJECT_BINARY_DIR}/docs/html/index.html"
    VERBATIM)
endif()

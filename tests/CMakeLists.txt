find_package(doctest REQUIRED)

# One doctest main shared by every test binary.
add_library(gdem_test_main OBJECT main.cpp)
target_link_libraries(gdem_test_main PUBLIC doctest::doctest gdem_build_flags)

# One binary per area; each area's sources are the *.cpp files of its folder. Shared set-ups and
# the policy type lists every contract test runs over are in support/.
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
  if(GDEM_SANITIZE_THREAD)
    set_tests_properties(${area} PROPERTIES ENVIRONMENT
      "OMP_TOOL_LIBRARIES=${GDEM_ARCHER_LIBRARY};TSAN_OPTIONS=ignore_noninstrumented_modules=1:halt_on_error=1:second_deadlock_stack=1")
  endif()
endfunction()

gdem_add_test_area(core)
# ThreadSanitizer's runtime defines malloc and the global operator new itself, which the
# allocation counter replaces: that area is left out of a ThreadSanitizer build.
if(NOT GDEM_SANITIZE_THREAD)
  gdem_add_test_area(alloc)
endif()
gdem_add_test_area(ensemble)
gdem_add_test_area(measure)
gdem_add_test_area(io)         # checkpoints and restarts
gdem_add_test_area(numeric)    # convergence orders, conservation, closed-form cases
gdem_add_test_area(regression) # one file per fixed bug, named by what broke
gdem_add_test_area(driver)
gdem_add_test_area(run)        # the run layer: steady state, outputs

# gdem-run command-line behaviour (needs the examples).
if(GDEM_BUILD_EXAMPLES)
  add_test(NAME driver_cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/driver/cli_errors.sh
                                          $<TARGET_FILE:gdem-run>)
  add_test(NAME driver_cli_run COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/driver/cli_run.sh
                                       $<TARGET_FILE:gdem-run>)
  add_test(NAME driver_cli_signals COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/driver/cli_signals.sh
                                       $<TARGET_FILE:gdem-run>)
  add_test(NAME driver_cli_dump COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/driver/cli_dump.sh
                                     $<TARGET_FILE:gdem-run>)
  add_test(NAME driver_cli_initial_state
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/driver/cli_initial_state.sh $<TARGET_FILE:gdem-run>)
  add_test(NAME driver_cli_restart
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/driver/driver_cli_restart.sh $<TARGET_FILE:gdem-run>)
  set_tests_properties(driver_cli_errors driver_cli_run driver_cli_signals driver_cli_dump
                       driver_cli_initial_state
                       PROPERTIES TIMEOUT 300)
  set_tests_properties(driver_cli_restart PROPERTIES TIMEOUT 1200)
  # Example 06 writes gdem-run's three output files through the installed run layer.
  add_test(NAME example_06_outputs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run/example06_outputs.sh
                   $<TARGET_FILE:custom_contact_law> $<TARGET_FILE:gdem-run>)
  set_tests_properties(example_06_outputs PROPERTIES TIMEOUT 300)
endif()

# gdem-study: run, resume, failures and emit on examples/studies/smoke.ini; figures from a fixed
# study.csv (needs Debian's python3-matplotlib). The SLURM and GNU parallel runs are in
# scripts/test_slurm.sh.
if(GDEM_BUILD_EXAMPLES)
  add_test(NAME study_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/study_cli.sh
                                  ${PROJECT_SOURCE_DIR}/scripts/gdem-study $<TARGET_FILE:gdem-run>
                                  $<TARGET_FILE:gdem-calibrate> ${PROJECT_SOURCE_DIR})
  set_tests_properties(study_cli PROPERTIES TIMEOUT 600)
  # until_steady: continuations in place, byte for byte a longer run, also through run-point.
  add_test(NAME study_extend COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/study_extend.sh
                                     ${PROJECT_SOURCE_DIR}/scripts/gdem-study ${PROJECT_SOURCE_DIR}
                                     $<TARGET_FILE:gdem-run> $<TARGET_FILE:gdem-calibrate>)
  set_tests_properties(study_extend PROPERTIES TIMEOUT 300)
endif()
add_test(NAME study_plot COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/study_plot.sh
                                 ${PROJECT_SOURCE_DIR}/scripts/gdem-study ${PROJECT_SOURCE_DIR})
set_tests_properties(study_plot PROPERTIES TIMEOUT 120)
# Study files expanded into points: per-value sections ([study mu_s=0.1]), the shipped studies.
add_test(NAME study_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/study_sweep.sh
                                  ${PROJECT_SOURCE_DIR}/scripts/gdem-study ${PROJECT_SOURCE_DIR})
set_tests_properties(study_sweep PROPERTIES TIMEOUT 120)
# Flowing, runaway, unsteady and arrested points of a fixed study folder (figures if matplotlib).
add_test(NAME study_classify COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/study_classify.sh
                                     ${PROJECT_SOURCE_DIR}/scripts/gdem-study ${PROJECT_SOURCE_DIR})
set_tests_properties(study_classify PROPERTIES TIMEOUT 120)
# Calibration groups of a fixed study folder, with gdem-calibrate's fits when it is built.
set(study_calibrate_args ${PROJECT_SOURCE_DIR}/scripts/gdem-study ${PROJECT_SOURCE_DIR})
if(GDEM_BUILD_EXAMPLES)
  list(APPEND study_calibrate_args $<TARGET_FILE:gdem-calibrate>)
endif()
add_test(NAME study_calibrate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/study_calibrate.sh
                                      ${study_calibrate_args})
set_tests_properties(study_calibrate PROPERTIES TIMEOUT 120)

# Fuzz regression inputs (fuzz/regressions/<target>/) and seeds (fuzz/corpus/<target>/) replayed
# through each fuzz target's entry point, built with the normal compiler (scripts/fuzz.sh fuzzes).
function(gdem_add_fuzz_replay target)
  add_executable(fuzz_replay_${target} ${PROJECT_SOURCE_DIR}/fuzz/fuzz_${target}.cpp
                                       ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
  target_link_libraries(fuzz_replay_${target} PRIVATE gdem::gdem gdem_build_flags ${ARGN})
  target_include_directories(fuzz_replay_${target} PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  add_test(NAME fuzz_replay_${target}
           COMMAND fuzz_replay_${target} ${PROJECT_SOURCE_DIR}/fuzz/corpus/${target}
                   ${PROJECT_SOURCE_DIR}/fuzz/regressions/${target})
  set_tests_properties(fuzz_replay_${target} PROPERTIES TIMEOUT 60)
endfunction()
gdem_add_fuzz_replay(checkpoint)
gdem_add_fuzz_replay(lammps_data)
if(GDEM_BUILD_EXAMPLES)
  find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
  gdem_add_fuzz_replay(config Boost::program_options)
endif()

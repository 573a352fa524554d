# tests/fit: the measured-data reader, the candidate mechanisms in ca-hcp,
# the coarse fitting lattice against the full one, and the hidden-effect
# tests (synth an effect, diagnose blind, find it).

# One fit test of the common shape: test_fit_<name> built from SOURCES and
# bctfit, after the plugins it loads (PLUGINS), run as ctest fit_<name> with
# examples/<CONFIG> and a work directory of its own (<build>/tests/fit/<name>);
# LABELS default "fit".
function(bct_fit_test name)
  cmake_parse_arguments(T "" "CONFIG;TIMEOUT" "SOURCES;PLUGINS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS "fit")
  endif()
  add_executable(test_fit_${name} ${T_SOURCES})
  target_link_libraries(test_fit_${name} PRIVATE bctfit)
  if(T_PLUGINS)
    add_dependencies(test_fit_${name} ${T_PLUGINS})
  endif()
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/${name})
  add_test(NAME fit_${name} COMMAND test_fit_${name} ${CMAKE_SOURCE_DIR}/examples/${T_CONFIG}
    ${CMAKE_CURRENT_BINARY_DIR}/${name})
  set_tests_properties(fit_${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
endfunction()

add_executable(test_fit_data test_data.c)
target_link_libraries(test_fit_data PRIVATE bctfit)
add_test(NAME fit_data COMMAND test_fit_data ${CMAKE_SOURCE_DIR}/examples/thesis_table_4_1.csv
  ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fit_data PROPERTIES LABELS "fit")

add_executable(test_fit_mechanisms test_mechanisms.c)
target_link_libraries(test_fit_mechanisms PRIVATE healing_testutil)
target_include_directories(test_fit_mechanisms PRIVATE ${CMAKE_SOURCE_DIR}/tests/healing)
add_test(NAME fit_mechanisms COMMAND test_fit_mechanisms)
set_tests_properties(fit_mechanisms PROPERTIES LABELS "fit")

# hidden effects: synth (60^3) -> diagnose blind (30^3) -> the hidden cause
add_executable(test_fit_hidden test_hidden.c diag_testsize.c)
target_link_libraries(test_fit_hidden PRIVATE bctfit)
add_dependencies(test_fit_hidden ca-hcp prescribed)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/hidden_quick ${CMAKE_CURRENT_BINARY_DIR}/hidden_low
  ${CMAKE_CURRENT_BINARY_DIR}/hidden_moderate ${CMAKE_CURRENT_BINARY_DIR}/hidden_clinic)
add_test(NAME fit_hidden COMMAND test_fit_hidden ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  ${CMAKE_CURRENT_BINARY_DIR}/hidden_quick quick)
# The full confusion tables (in-family, every effect at three noise levels;
# the level set against the CA both ways; outside the model family) are a
# bench, not a test: bench/fit_confusion.sh prints them for the README
# (about 25 min of CPU; they were 13 min of CI's CPU). CI keeps fit_hidden
# above and fit_outside below, which assert the key numbers.
add_dependencies(test_fit_hidden levelset)

# outside the model family: an analytic law and the level-set model make
# the data (3-4 visits, volume or diameters only, log-normal noise and an
# outlier; 6 visits with both), the CA diagnoses them: `none` on null data at
# every noise level, the analytic bi-exponential's slower late phase named
# as decay or radiotherapy
add_executable(test_fit_outside test_outside.c diag_testsize.c)
target_link_libraries(test_fit_outside PRIVATE bctfit)
add_dependencies(test_fit_outside ca-hcp prescribed levelset)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/outside)
add_test(NAME fit_outside COMMAND test_fit_outside ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  ${CMAKE_SOURCE_DIR}/examples/diagnose-levelset.ini ${CMAKE_CURRENT_BINARY_DIR}/outside ci)
set_tests_properties(fit_outside PROPERTIES LABELS "fit;slow" TIMEOUT 900)
# two effects at once (lag + seroma from the level set, 6 visits, volume and
# diameters): the dominant effect or both named, pairs fitted beside it, and
# `none` with nothing hidden (`pair old`, without the second step, fails)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/outside_pair)
add_test(NAME fit_outside_pair COMMAND test_fit_outside ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  ${CMAKE_SOURCE_DIR}/examples/diagnose-levelset.ini ${CMAKE_CURRENT_BINARY_DIR}/outside_pair pair)
set_tests_properties(fit_outside_pair PROPERTIES LABELS "fit;slow" TIMEOUT 900)

add_executable(test_fit_lattice_scale test_lattice_scale.c)
target_link_libraries(test_fit_lattice_scale PRIVATE bctfit)
add_dependencies(test_fit_lattice_scale ca-hcp prescribed)
add_test(NAME fit_lattice_scale COMMAND test_fit_lattice_scale ${CMAKE_SOURCE_DIR}/examples/ca-nostress.ini)
set_tests_properties(fit_lattice_scale PROPERTIES LABELS "fit")

# 10^5 visits read and fitted in linear time (the TIMEOUT catches quadratic
# time: hours before, about a second now)
bct_fit_test(data_scale SOURCES test_data_scale.c exp_curve.c CONFIG diagnose.ini TIMEOUT 60)

# the noise is estimated from the data, the file's sd_ column ignored
bct_fit_test(noise SOURCES test_noise.c exp_curve.c CONFIG diagnose.ini TIMEOUT 60)

# a series that starts weeks after surgery: the initial volume is fitted
# (--from-surgery), given noise (--volume-error), refusals named
bct_fit_test(from_surgery SOURCES test_from_surgery.c exp_curve.c CONFIG diagnose.ini TIMEOUT 60)

# an ensemble's seeds on 1 and 2 threads give bit-identical curves, for
# the reduced and the coupled model
add_executable(test_fit_threads test_threads.c)
target_link_libraries(test_fit_threads PRIVATE bctfit)
add_dependencies(test_fit_threads ca-hcp prescribed neohookean tgf-implicit)
add_test(NAME fit_threads COMMAND test_fit_threads ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  ${CMAKE_SOURCE_DIR}/examples/default.ini)
set_tests_properties(fit_threads PROPERTIES LABELS "fit" TIMEOUT 300)

# bct fit / bct diagnose refuse what they cannot fit: exit code 1, file named
add_test(NAME fit_cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh ${BCT_BIN_DIR}
  ${CMAKE_SOURCE_DIR}/examples/diagnose.ini ${CMAKE_CURRENT_BINARY_DIR}/cli_errors)
set_tests_properties(fit_cli_errors PROPERTIES LABELS "fit" TIMEOUT 600)

# bct diagnose's JSON parses, and names the data file exactly, whatever
# characters its name holds (quote, backslash, newline, tab, UTF-8)
add_executable(test_json_names test_json_names.c)
target_link_libraries(test_json_names PRIVATE bcthost PkgConfig::JSONGLIB)
add_dependencies(test_json_names bct-diagnose ca-hcp prescribed)
add_test(NAME fit_json_names COMMAND test_json_names $<TARGET_FILE:bct-diagnose>
  ${CMAKE_SOURCE_DIR}/examples/diagnose.ini ${CMAKE_CURRENT_BINARY_DIR}/json_names)
set_tests_properties(fit_json_names PROPERTIES LABELS "fit" TIMEOUT 120)

# bct diagnose --cohort: three patients and a bad series, serially and on 2
# MPI ranks (mpirun in a private network namespace, bct-mpi-local): verdicts,
# the bad file named, the outputs byte-identical. Open MPI's own allocations
# at exit are not ours to suppress: nosan.
if(BCT_MPI)
  add_test(NAME fit_cohort COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cohort.sh ${BCT_BIN_DIR}
    ${CMAKE_SOURCE_DIR}/examples/diagnose.ini ${CMAKE_CURRENT_BINARY_DIR}/cohort mpi)
  set_tests_properties(fit_cohort PROPERTIES LABELS "fit;nosan" TIMEOUT 300)
endif()
# the serial cohort alone, also in the sanitizer build
add_test(NAME fit_cohort_serial COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cohort.sh ${BCT_BIN_DIR}
  ${CMAKE_SOURCE_DIR}/examples/diagnose.ini ${CMAKE_CURRENT_BINARY_DIR}/cohort_serial serial)
set_tests_properties(fit_cohort_serial PROPERTIES LABELS "fit" TIMEOUT 300)
# bct diagnose on the coupled FE + TGF + CA model (examples/default.ini), tiny
# design (20^3, 15 mm mesh, 2 seeds, lag and strain): completes, says it ran
# the coupled mechanics, reports its cost per candidate, names none on the
# coupled model's own null series; alpha1 acts through the FE field (41 s CPU;
# 426 s wall at load 7-9 on 2 cores: slow)
bct_fit_test(coupled SOURCES test_coupled.c PLUGINS ca-hcp neohookean tgf-implicit CONFIG default.ini
  LABELS fit slow TIMEOUT 900)

# the fit's clock: a model reading day-valued keys (a seroma resorbed in
# days) runs at the fitted step length; the reduced CA is found clock-free
bct_fit_test(clock SOURCES test_clock.c PLUGINS ca-hcp prescribed CONFIG diagnose.ini TIMEOUT 120)

# what a search costs in model runs: no ensemble run twice (Brent's bracket
# is the grid's), a failing ensemble stops its later seeds
bct_fit_test(search_runs SOURCES test_search_runs.c PLUGINS ca-hcp prescribed CONFIG diagnose.ini TIMEOUT 120)

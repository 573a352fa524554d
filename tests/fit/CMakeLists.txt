# tests/fit: the measured-data reader, the candidate mechanisms in ca-hcp,
# the coarse fitting lattice against the full one, and the hidden-effect
# tests (synth an effect, diagnose blind, find it).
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
add_executable(test_fit_hidden test_hidden.c)
target_link_libraries(test_fit_hidden PRIVATE bctfit)
add_dependencies(test_fit_hidden ca-hcp prescribed)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/hidden_quick ${CMAKE_CURRENT_BINARY_DIR}/hidden_low
  ${CMAKE_CURRENT_BINARY_DIR}/hidden_moderate ${CMAKE_CURRENT_BINARY_DIR}/hidden_clinic)
add_test(NAME fit_hidden COMMAND test_fit_hidden ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  ${CMAKE_CURRENT_BINARY_DIR}/hidden_quick quick)
# the confusion table: two strict halves that ctest -j2 runs side by side
# (about 5 min CPU each), and clinic noise, reported only and kept out of
# the fit and slow labels for time (ctest -L report)
foreach(level low moderate clinic)
  add_test(NAME fit_confusion_${level} COMMAND test_fit_hidden ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
    ${CMAKE_CURRENT_BINARY_DIR}/hidden_${level} confusion ${level})
endforeach()
set_tests_properties(fit_hidden PROPERTIES LABELS "fit" TIMEOUT 900)
set_tests_properties(fit_confusion_low fit_confusion_moderate PROPERTIES LABELS "fit;slow" TIMEOUT 1800)
set_tests_properties(fit_confusion_clinic PROPERTIES LABELS "report" TIMEOUT 1800)

# outside the model family: data made by the level-set model, diagnosed
# with the CA, and the other way round (none, lag, contraction, seroma)
add_dependencies(test_fit_hidden levelset)
foreach(dir ls2ca ca2ls)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cross_${dir})
endforeach()
add_test(NAME fit_cross_ls2ca COMMAND test_fit_hidden ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  ${CMAKE_CURRENT_BINARY_DIR}/cross_ls2ca cross ${CMAKE_SOURCE_DIR}/examples/diagnose-levelset.ini
  none lag contraction seroma)
add_test(NAME fit_cross_ca2ls COMMAND test_fit_hidden ${CMAKE_SOURCE_DIR}/examples/diagnose-levelset.ini
  ${CMAKE_CURRENT_BINARY_DIR}/cross_ca2ls cross ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  none lag contraction seroma)
set_tests_properties(fit_cross_ls2ca fit_cross_ca2ls PROPERTIES LABELS "fit;slow" TIMEOUT 1200)

add_executable(test_fit_lattice_scale test_lattice_scale.c)
target_link_libraries(test_fit_lattice_scale PRIVATE bctfit)
add_dependencies(test_fit_lattice_scale ca-hcp prescribed)
add_test(NAME fit_lattice_scale COMMAND test_fit_lattice_scale ${CMAKE_SOURCE_DIR}/examples/ca-nostress.ini)
set_tests_properties(fit_lattice_scale PROPERTIES LABELS "fit")

# 10^5 visits read and fitted in linear time (the TIMEOUT catches quadratic
# time: hours before, about a second now)
add_executable(test_fit_data_scale test_data_scale.c)
target_link_libraries(test_fit_data_scale PRIVATE bctfit)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/data_scale)
add_test(NAME fit_data_scale COMMAND test_fit_data_scale ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
  ${CMAKE_CURRENT_BINARY_DIR}/data_scale)
set_tests_properties(fit_data_scale PROPERTIES LABELS "fit" TIMEOUT 60)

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

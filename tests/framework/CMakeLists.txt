# Framework tests: config, plugin loading, the bus over LCM (in a private
# network namespace), and end-to-end runs of bct with the test plugins.
set(NETNS ${CMAKE_CURRENT_SOURCE_DIR}/netns-run)

add_executable(test_config test_config.c)
target_link_libraries(test_config PRIVATE bctbus)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work_config)
add_test(NAME framework.config COMMAND test_config ${CMAKE_CURRENT_BINARY_DIR}/work_config)

add_executable(test_plugin_load test_plugin_load.c)
target_link_libraries(test_plugin_load PRIVATE bctbus)
add_test(NAME framework.plugin_load COMMAND test_plugin_load)

add_executable(test_bus test_bus.c)
target_link_libraries(test_bus PRIVATE bctbus)
add_test(NAME framework.bus COMMAND ${NETNS} $<TARGET_FILE:test_bus>)

# h5flip: one bit flipped in a dataset's stored data (badckpt, io_verify).
add_executable(h5flip h5flip.c)
target_include_directories(h5flip PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(h5flip PRIVATE ${HDF5_C_LIBRARIES})

foreach(case sequential parallel multirate ends fails badoutput progress killed interrupted schedstop hangup sigterm orphans badconfig multihost inprocess replay monitor restart resume badckpt loss twins diskfull gravity outcome)
  add_test(NAME framework.e2e.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e.sh ${case} ${BCT_BIN_DIR} ${CMAKE_CURRENT_BINARY_DIR}/e2e-${case})
endforeach()
add_executable(test_output test_output.c)
target_link_libraries(test_output PRIVATE bctckpt)
add_test(NAME framework.output COMMAND test_output ${CMAKE_CURRENT_BINARY_DIR}/work_output)

set_tests_properties(framework.config framework.plugin_load framework.bus framework.output PROPERTIES LABELS framework)
# framework.output flips every byte of a checkpoint; HDF5 1.10.8 leaks an
# object header that fails its checksum (tests/reliability/lsan.supp,
# leak:H5O_protect). The suppression needs the whole stack, which ASan's fast
# unwinder loses inside libhdf5 (built without frame pointers); the other
# options are .ci/test's. Ignored outside the sanitizer build.
set_tests_properties(framework.output PROPERTIES
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0")

# The directory graph has no cycle (README "Layout"): fails on the layout
# before bus/core existed, where plugins/io/logger.c included bus headers.
add_test(NAME framework.layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers.sh ${CMAKE_SOURCE_DIR})

# The plugin SDK from an install: examples/plugin built against it and run
# on the bus; an undefined symbol refused by bct check. Once is enough (the
# optimised build), the sanitizers have nothing to add to a build recipe.
add_test(NAME framework.sdk COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sdk.sh ${CMAKE_BINARY_DIR}
         ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work_sdk)
set_tests_properties(framework.sdk PROPERTIES LABELS "framework;nosan" TIMEOUT 300)

# The command line of every command (issue 17), a case a finding (cli.sh):
# --opt=value and short options, "unknown option", --version (version and
# commit), the record's version attributes, help, plot/compare --format.
foreach(case options unknown version record help format)
  add_test(NAME framework.cli.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh ${case} ${BCT_BIN_DIR}
           ${CMAKE_CURRENT_BINARY_DIR}/cli-${case} ${PROJECT_VERSION} ${BCT_GIT_COMMIT}
           ${CMAKE_SOURCE_DIR}/examples/diagnose.ini)
  set_tests_properties(framework.cli.${case} PROPERTIES LABELS framework TIMEOUT 300)
endforeach()

# What bct monitor shows over a whole run, frame by frame, against the
# record: the step's own numbers, % of the step-0 volume, the gravity solve
# waited for, 80 columns, "ended" after a normal end.
add_test(NAME framework.monitor COMMAND ${NETNS} bash ${CMAKE_CURRENT_SOURCE_DIR}/monitor.sh ${BCT_BIN_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/monitor)
set_tests_properties(framework.monitor PROPERTIES LABELS framework TIMEOUT 120)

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

foreach(case sequential parallel multirate ends fails killed interrupted schedstop hangup sigterm orphans badconfig multihost inprocess replay monitor restart resume badckpt loss twins diskfull gravity outcome)
  add_test(NAME framework.e2e.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e.sh ${case} ${BCT_BIN_DIR} ${CMAKE_CURRENT_BINARY_DIR}/e2e-${case})
endforeach()
add_executable(test_output test_output.c)
target_link_libraries(test_output PRIVATE bctckpt)
add_test(NAME framework.output COMMAND test_output ${CMAKE_CURRENT_BINARY_DIR}/work_output)

set_tests_properties(framework.config framework.plugin_load framework.bus framework.output PROPERTIES LABELS framework)

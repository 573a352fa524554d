# Reliability tests, "bad input" part (issue 7): the fuzz targets' corpus and
# every crash they found replayed through the same code (built here with the
# project's compiler, so also under ASan+UBSan), the bus' wire checks, a
# short libFuzzer run (clang), malformed messages injected into a real run,
# hostile record and label files.
set(FUZZ_DIR ${CMAKE_SOURCE_DIR}/bench/fuzz)
set(NETNS ${CMAKE_SOURCE_DIR}/tests/framework/netns-run)

# The bus targets include bus/bus.c itself (to reach its static receive
# path), so they link everything bctbus has except bus.c.
foreach(t fuzz_msg fuzz_chunk)
  add_executable(${t}_replay ${FUZZ_DIR}/${t}.c ${FUZZ_DIR}/replay.c ${CMAKE_SOURCE_DIR}/bus/msgconv.c)
  target_include_directories(${t}_replay PRIVATE ${FUZZ_DIR} ${CMAKE_SOURCE_DIR}/bus)
  target_link_libraries(${t}_replay PRIVATE bcthost bctmsg PkgConfig::LCM pthread)
endforeach()
add_executable(fuzz_config_replay ${FUZZ_DIR}/fuzz_config.c ${FUZZ_DIR}/replay.c)
target_link_libraries(fuzz_config_replay PRIVATE bcthost)
add_executable(fuzz_record_replay ${FUZZ_DIR}/fuzz_record.c ${FUZZ_DIR}/replay.c)
target_link_libraries(fuzz_record_replay PRIVATE bctrecord)

set(FUZZ_REPLAYED fuzz_msg fuzz_chunk fuzz_config fuzz_record)
if(TARGET bctfit)
  add_executable(fuzz_data_replay ${FUZZ_DIR}/fuzz_data.c ${FUZZ_DIR}/replay.c)
  target_link_libraries(fuzz_data_replay PRIVATE bctfit)
  list(APPEND FUZZ_REPLAYED fuzz_data)
endif()

foreach(t ${FUZZ_REPLAYED})
  add_test(NAME reliability.replay_${t}
           COMMAND ${t}_replay ${FUZZ_DIR}/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${t})
  # Before the SWMR fix one of the record crashes took over ten minutes.
  set_tests_properties(reliability.replay_${t} PROPERTIES TIMEOUT 60 LABELS reliability)
endforeach()
# libhdf5 1.10 leaks on the error paths of some corrupt files (stacks end in
# libhdf5_serial, no caller of ours), as bench/fuzz/run.sh says; the target
# itself checks that the reader leaves no HDF5 identifier open instead.
set_tests_properties(reliability.replay_fuzz_record PROPERTIES
                     ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")

add_executable(test_wire test_wire.c ${CMAKE_SOURCE_DIR}/bus/msgconv.c)
target_include_directories(test_wire PRIVATE ${FUZZ_DIR} ${CMAKE_SOURCE_DIR}/bus)
target_link_libraries(test_wire PRIVATE bcthost bctmsg PkgConfig::LCM pthread)
add_test(NAME reliability.wire COMMAND test_wire)

# A short libFuzzer run of every target (clang; skipped without it). Under
# the sanitizer build the same binaries run again, so a shorter run there.
if(BCT_SANITIZE)
  set(FUZZ_SECONDS 5)
else()
  set(FUZZ_SECONDS 18)
endif()
add_test(NAME reliability.fuzz_short COMMAND bash ${FUZZ_DIR}/run.sh --short ${CMAKE_BINARY_DIR})
set_tests_properties(reliability.fuzz_short PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400
                     ENVIRONMENT BCT_FUZZ_SECONDS=${FUZZ_SECONDS})

set_tests_properties(reliability.wire reliability.fuzz_short PROPERTIES LABELS reliability)

# Hostile files: truncated and misshapen records, huge declared sizes, label
# volumes with labels out of range (the mechanics plugin loads them).
add_executable(test_hostile test_hostile.c)
target_include_directories(test_hostile PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_hostile PRIVATE bctrecord bcthost ${HDF5_C_LIBRARIES})
add_test(NAME reliability.hostile_files
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile.sh $<TARGET_FILE:test_hostile>
                 ${CMAKE_CURRENT_BINARY_DIR}/hostile ${BCT_SANITIZE})
set_tests_properties(reliability.hostile_files PROPERTIES LABELS reliability TIMEOUT 60)

# Malformed but well-typed messages injected into a real run (own namespace).
add_executable(inject inject.c)
target_link_libraries(inject PRIVATE bctmsg PkgConfig::LCM m)
add_test(NAME reliability.malformed
         COMMAND ${NETNS} bash ${CMAKE_CURRENT_SOURCE_DIR}/malformed.sh ${BCT_BIN_DIR} $<TARGET_FILE:inject>
                 ${CMAKE_CURRENT_BINARY_DIR}/malformed)
set_tests_properties(reliability.malformed PROPERTIES LABELS reliability TIMEOUT 120)

# One writer per record (lock file), replay never into its own input; and the
# files a run creates: exclusive creation, run id rule, replay's config.
foreach(case writers outputs)
  add_test(NAME reliability.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/runfiles.sh ${case} ${BCT_BIN_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/runfiles-${case})
  set_tests_properties(reliability.${case} PROPERTIES LABELS reliability TIMEOUT 120)
endforeach()

# A bus run SIGKILLed (process group) at 8 moments and resumed each time:
# committed checkpoints only, none = start again from step 0 (bct run makes
# its own namespace).
add_test(NAME reliability.kill_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume.sh ${BCT_BIN_DIR} ${CMAKE_CURRENT_BINARY_DIR}/kill_resume)
set_tests_properties(reliability.kill_resume PROPERTIES LABELS reliability TIMEOUT 120)

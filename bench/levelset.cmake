# bench/levelset.cmake: the level-set healing model's speed (prints figures).
#   build/bin/bench_levelset [reps]
add_executable(bench_levelset ${CMAKE_CURRENT_LIST_DIR}/bench_levelset.c)
target_link_libraries(bench_levelset PRIVATE lshealing healing_testutil)
target_include_directories(bench_levelset PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/tests/healing)

# bench/healing.cmake: the healing CA's speed (prints figures).
#   build-healing/bin/bench_ca [reps]
add_executable(bench_ca ${CMAKE_CURRENT_LIST_DIR}/bench_ca.c)
target_link_libraries(bench_ca PRIVATE cahcp)

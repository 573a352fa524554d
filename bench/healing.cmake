# bench/healing.cmake: the healing CA's speed (prints figures).
#   build-healing/bin/bench_ca [reps]
add_executable(bench_ca ${CMAKE_CURRENT_LIST_DIR}/bench_ca.c)
target_link_libraries(bench_ca PRIVATE cahcp)
# Convergence of the CA's volume curve at fixed physical rates (issue 16):
#   build/bin/bench_kinetics [--seeds S] [--lattice] [key=value ...]
add_executable(bench_kinetics ${CMAKE_CURRENT_LIST_DIR}/bench_kinetics.c)
target_link_libraries(bench_kinetics PRIVATE cahcp m)

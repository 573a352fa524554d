# bench/fit.cmake: the fitting layer's coupled-model cost (prints figures).
#   build/bin/bench_fit_coupled examples/default.ini 60 30 4 - mechanics.voxel_mm=10
add_executable(bench_fit_coupled ${CMAKE_CURRENT_LIST_DIR}/bench_fit_coupled.c)
target_link_libraries(bench_fit_coupled PRIVATE bctfit m)

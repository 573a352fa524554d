# Framework benchmarks: the bus against bare LCM.
add_executable(bench_bus ${CMAKE_CURRENT_LIST_DIR}/bench_bus.c)
target_link_libraries(bench_bus PRIVATE bctbus pthread)

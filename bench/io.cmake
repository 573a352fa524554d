# bench/io.cmake: the run record's cost at thesis scale (prints figures).
#   build-io/bin/io_bench /tmp/bench_io.h5 60 87
add_executable(io_bench ${CMAKE_CURRENT_LIST_DIR}/io_bench.c)
target_link_libraries(io_bench PRIVATE bctrecord m)

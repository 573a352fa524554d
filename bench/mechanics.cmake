# bench/mechanics.cmake: the FE mechanics benchmark (bench_fe).
add_executable(bench_fe ${CMAKE_CURRENT_LIST_DIR}/bench_fe.c ${CMAKE_CURRENT_LIST_DIR}/fe_scale.c
  ${CMAKE_CURRENT_LIST_DIR}/fe_coupled.c)
target_link_libraries(bench_fe PRIVATE bctfe bcthost bctrecord)

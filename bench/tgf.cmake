# bench/tgf.cmake: the TGF plugin's cost per healing step (prints figures).
#   build-tgf/bin/bench_tgf [--full]
add_executable(bench_tgf ${CMAKE_CURRENT_LIST_DIR}/bench_tgf.c $<TARGET_OBJECTS:tgfcore>)
target_include_directories(bench_tgf PRIVATE ${CMAKE_SOURCE_DIR}/plugins/tgf ${SUITESPARSE_INCLUDE})
target_link_libraries(bench_tgf PRIVATE ${BCT_TGF_LIBS})

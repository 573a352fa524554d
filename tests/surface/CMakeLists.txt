# tests/surface: registration of a surface scan to the model's skin and the
# signed distance (issue 12), on an analytic breast-like skin.
add_executable(test_surface test_surface.c breast_surface.c)
target_link_libraries(test_surface PRIVATE bctsurface PkgConfig::GSL)
add_test(NAME surface_register COMMAND test_surface ${CMAKE_CURRENT_BINARY_DIR}/work_surface)
set_tests_properties(surface_register PROPERTIES LABELS "io" TIMEOUT 300)

add_test(NAME surface_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh ${BCT_BIN_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/work_cli)
set_tests_properties(surface_cli PROPERTIES LABELS "io" TIMEOUT 300)

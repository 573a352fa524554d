# tests/surface: registration of a surface scan to the model's skin and the
# signed distance (issue 12), on an analytic breast-like skin.
add_executable(test_surface test_surface.c breast_surface.c)
target_link_libraries(test_surface PRIVATE bctsurface PkgConfig::GSL)
add_test(NAME surface_register COMMAND test_surface ${CMAKE_CURRENT_BINARY_DIR}/work_surface)
set_tests_properties(surface_register PROPERTIES LABELS "io" TIMEOUT 300)

add_test(NAME surface_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh ${BCT_BIN_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/work_cli)
set_tests_properties(surface_cli PROPERTIES LABELS "io" TIMEOUT 300)

# Scans made by the FE model with a hidden cause (tests/surface/small.ini,
# 8 mm voxels): ICP recovers the misplacement (2-18 s); diagnose names each
# hidden cause (21-120 s each on a loaded 2-core machine: slow).
add_executable(test_surface_diag test_surface_diag.c)
target_include_directories(test_surface_diag PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(test_surface_diag PRIVATE bctsurface PkgConfig::GSL PkgConfig::GLIB)
add_dependencies(test_surface_diag neohookean)
foreach(case icp none stiffness skin posture unloaded skinsoft)
  add_test(NAME surface_fe_${case} COMMAND test_surface_diag ${CMAKE_CURRENT_SOURCE_DIR}/small.ini
           ${CMAKE_CURRENT_BINARY_DIR}/work_diag ${case})
  if(case STREQUAL "icp")
    set_tests_properties(surface_fe_${case} PROPERTIES LABELS "io" TIMEOUT 300)
  else()
    set_tests_properties(surface_fe_${case} PROPERTIES LABELS "io;slow" TIMEOUT 600)
  endif()
endforeach()

# tests/mechanics: the FE mechanics plugins (neohookean, linear-elastic).
add_library(fetestutil STATIC fe_testutil.c)
target_link_libraries(fetestutil PUBLIC bctfe)

add_executable(test_fe_verify test_fe_verify.c)
target_link_libraries(test_fe_verify PRIVATE fetestutil PkgConfig::GSL)
foreach(case uniaxial patch column newton rotation energy bad_input solvers unload)
  add_test(NAME mechanics_${case} COMMAND test_fe_verify ${case})
  set_tests_properties(mechanics_${case} PROPERTIES LABELS "mechanics")
endforeach()

# The mesher slab by slab against its oracle (the whole corner lattice).
add_executable(test_fe_mesh test_fe_mesh.c mesh_reference.c)
target_link_libraries(test_fe_mesh PRIVATE fetestutil PkgConfig::GSL)
foreach(case phantom random sparse)
  add_test(NAME mechanics_mesh_${case} COMMAND test_fe_mesh ${case})
  set_tests_properties(mechanics_mesh_${case} PROPERTIES LABELS "mechanics")
endforeach()

# Mechanics at scale: threaded assembly bit for bit, multigrid against CHOLMOD, the V-cycle's
# node-block products against its compressed rows.
add_executable(test_fe_scale test_fe_scale.c)
target_link_libraries(test_fe_scale PRIVATE fetestutil)
foreach(case threads mg_uniaxial mg_patch mg_column mg_phantom mg_resolve mg_blocks)
  add_test(NAME mechanics_scale_${case} COMMAND test_fe_scale ${case})
  set_tests_properties(mechanics_scale_${case} PROPERTIES LABELS "mechanics")
endforeach()

add_executable(test_fe_plugin test_fe_plugin.c)
target_link_libraries(test_fe_plugin PRIVATE fetestutil ${CMAKE_DL_LIBS})
target_compile_definitions(test_fe_plugin PRIVATE BCT_PLUGIN_DIR="${BCT_PLUGIN_DIR}")
add_dependencies(test_fe_plugin neohookean linear-elastic)
foreach(case abi cavity files checkpoint h5 errors direction compare resolve)
  add_test(NAME mechanics_plugin_${case} COMMAND test_fe_plugin ${case})
  set_tests_properties(mechanics_plugin_${case} PROPERTIES LABELS "mechanics")
endforeach()
add_test(NAME mechanics_plugin_refine COMMAND test_fe_plugin refine)
set_tests_properties(mechanics_plugin_refine PROPERTIES LABELS "mechanics;slow")

add_executable(test_fe_healed test_fe_healed.c)
target_link_libraries(test_fe_healed PRIVATE fetestutil)
foreach(case growth_cube lame eshelby birth_force healed sampling)
  add_test(NAME mechanics_healed_${case} COMMAND test_fe_healed ${case})
  set_tests_properties(mechanics_healed_${case} PROPERTIES LABELS "mechanics")
endforeach()

# The plugin in the coupled run (bct run --in-process or on the bus): the old rule's record,
# resume, alpha1 over 5 seeds and the default run's deformity (the last two slow).
foreach(case oldrule resume alpha1 default)
  add_test(NAME mechanics_coupled_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/coupled.sh ${case} ${BCT_BIN_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/coupled-${case} ${PROJECT_SOURCE_DIR}/examples)
  set_tests_properties(mechanics_coupled_${case} PROPERTIES LABELS "mechanics")
endforeach()
set_tests_properties(mechanics_coupled_alpha1 mechanics_coupled_default PROPERTIES LABELS "mechanics;slow")

# The shipped parametric breast (examples/breast): generator, anthropometry, a 10 mm gravity
# solve, the example config in one process, the synthetic scan (28 s at load 2, 50-75 s at load 9).
add_test(NAME mechanics_breast COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/breast.sh ${BCT_BIN_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/breast ${PROJECT_SOURCE_DIR})
set_tests_properties(mechanics_breast PROPERTIES LABELS "mechanics" TIMEOUT 300)

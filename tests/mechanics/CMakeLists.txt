# tests/mechanics: the FE mechanics plugins (neohookean, linear-elastic).
add_library(fetestutil STATIC fe_testutil.c)
target_link_libraries(fetestutil PUBLIC bctfe)

add_executable(test_fe_verify test_fe_verify.c)
target_link_libraries(test_fe_verify PRIVATE fetestutil PkgConfig::GSL)
foreach(case uniaxial patch column newton rotation energy bad_input)
  add_test(NAME mechanics_${case} COMMAND test_fe_verify ${case})
  set_tests_properties(mechanics_${case} PROPERTIES LABELS "mechanics")
endforeach()

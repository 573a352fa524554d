# tests/tgf: verification of the tgf-implicit plugin, in-process (no bus).
add_executable(test_tgf test_tgf.c tgf_harness.c $<TARGET_OBJECTS:tgfcore>)
target_include_directories(test_tgf PRIVATE ${CMAKE_SOURCE_DIR}/plugins/tgf ${SUITESPARSE_INCLUDE})
target_link_libraries(test_tgf PRIVATE ${BCT_TGF_LIBS} PkgConfig::GSL)

foreach(t analytic decay mass symmetry restart pattern modes badinput)
  add_test(NAME tgf_${t} COMMAND test_tgf ${t})
  set_tests_properties(tgf_${t} PROPERTIES LABELS "tgf")
endforeach()

# The module itself, loaded the way the host loads it.
add_executable(test_tgf_module test_tgf_module.c)
target_link_libraries(test_tgf_module PRIVATE bctplugin ${CMAKE_DL_LIBS})
add_dependencies(test_tgf_module tgf-implicit)
add_test(NAME tgf_module COMMAND test_tgf_module $<TARGET_FILE:tgf-implicit>)
set_tests_properties(tgf_module PROPERTIES LABELS "tgf")

# tests/healing: the HCP lattice, cavity geometry and sampling, the CA's
# rules, its chapter-4 checks, fast vs reference, and the prescribed plugin.
add_library(healing_testutil STATIC ca_run.c)
target_link_libraries(healing_testutil PUBLIC cahcp ${CMAKE_DL_LIBS})

function(healing_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE healing_testutil ${CMAKE_DL_LIBS})
endfunction()

healing_test(test_lattice)
healing_test(test_ca_rules)
healing_test(test_ca_chapter4)
healing_test(test_ca_reference)
healing_test(test_kinetics)

add_test(NAME healing_lattice COMMAND test_lattice)
add_test(NAME healing_rules COMMAND test_ca_rules $<TARGET_FILE:ca-hcp>)
add_test(NAME healing_nostress COMMAND test_ca_chapter4 nostress)
add_test(NAME healing_halfspace COMMAND test_ca_chapter4 halfspace)
add_test(NAME healing_calibration COMMAND test_ca_chapter4 calibration)
add_test(NAME healing_reference COMMAND test_ca_reference)
add_test(NAME healing_kinetics COMMAND test_kinetics)
set_tests_properties(healing_kinetics PROPERTIES LABELS "healing")
set_tests_properties(healing_lattice healing_rules healing_nostress healing_halfspace
  healing_calibration healing_reference PROPERTIES LABELS "healing")
set_tests_properties(healing_reference healing_halfspace PROPERTIES LABELS "healing;slow")
add_dependencies(test_ca_rules ca-hcp)

# The fitted physical rate on the 30^3 and 60^3 fitting lattices (needs the
# fitting layer and the in-process prescribed mechanics).
if(TARGET bctfit AND TARGET prescribed)
  add_executable(test_kinetics_fit test_kinetics_fit.c)
  target_include_directories(test_kinetics_fit PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(test_kinetics_fit PRIVATE bctfit)
  add_dependencies(test_kinetics_fit ca-hcp prescribed)
  add_test(NAME healing_kinetics_fit COMMAND test_kinetics_fit ${CMAKE_CURRENT_SOURCE_DIR}/kinetics.ini
    ${CMAKE_CURRENT_SOURCE_DIR}/kinetics_lattice.ini ${CMAKE_CURRENT_SOURCE_DIR}/kinetics_data.csv)
  set_tests_properties(healing_kinetics_fit PROPERTIES LABELS "healing;fit")
  if(BCT_SANITIZE)
    set_tests_properties(healing_kinetics_fit PROPERTIES ENVIRONMENT "BCT_SANITIZE=1")
  endif()
endif()

# prescribed lives in plugins/mechanics; skip its test if that tree lacks it
if(TARGET prescribed)
  healing_test(test_prescribed)
  target_include_directories(test_prescribed PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(test_prescribed PRIVATE ${HDF5_C_LIBRARIES})
  add_dependencies(test_prescribed prescribed ca-hcp)
  add_test(NAME healing_prescribed COMMAND test_prescribed $<TARGET_FILE:prescribed> $<TARGET_FILE:ca-hcp>)
  set_tests_properties(healing_prescribed PROPERTIES LABELS "healing")
endif()

# Sanitizer builds are ~3x slower: the chapter-4 and reference tests then
# run fewer seeds / a smaller lattice (they read BCT_SANITIZE=1).
if(BCT_SANITIZE)
  set_tests_properties(healing_nostress healing_halfspace healing_calibration healing_reference
    PROPERTIES ENVIRONMENT "BCT_SANITIZE=1")
  set_tests_properties(healing_kinetics PROPERTIES ENVIRONMENT "BCT_SANITIZE=1")
endif()

# End to end on the bus (needs the framework's launcher and processes).
if(TARGET bct AND TARGET prescribed)
  healing_test(test_ca_bus)
  target_include_directories(test_ca_bus PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(test_ca_bus PRIVATE ${HDF5_C_LIBRARIES})
  add_dependencies(test_ca_bus bct bct-component bct-scheduler bct-logger ca-hcp prescribed)
  add_test(NAME healing_bus COMMAND test_ca_bus $<TARGET_FILE:bct> ${CMAKE_SOURCE_DIR}/examples)
  set_tests_properties(healing_bus PROPERTIES LABELS "healing" TIMEOUT 240
    ENVIRONMENT "BCT_PLUGIN_PATH=$<TARGET_FILE_DIR:ca-hcp>;BCT_SANITIZE=$<BOOL:${BCT_SANITIZE}>")
endif()

# The level-set healing model (plugin levelset): in process, then the swap
# into a coupled run and into a replay of a ca-hcp record.
healing_test(test_levelset)
target_link_libraries(test_levelset PRIVATE lshealing)
add_dependencies(test_levelset levelset)
foreach(mode sphere halfspace resolution seroma curvature tgf ellipsoid mechanisms)
  add_test(NAME healing_levelset_${mode} COMMAND test_levelset ${mode})
  set_tests_properties(healing_levelset_${mode} PROPERTIES LABELS "healing")
endforeach()
add_test(NAME healing_levelset_resume COMMAND test_levelset resume $<TARGET_FILE:levelset>)
set_tests_properties(healing_levelset_resume PROPERTIES LABELS "healing")
if(TARGET bct AND TARGET prescribed)
  add_test(NAME healing_levelset_swap
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/levelset_swap.sh $<TARGET_FILE_DIR:bct> ${CMAKE_SOURCE_DIR}/examples
            ${CMAKE_CURRENT_BINARY_DIR}/levelset-swap)
  set_tests_properties(healing_levelset_swap PROPERTIES LABELS "healing" TIMEOUT 120
    ENVIRONMENT "BCT_PLUGIN_PATH=$<TARGET_FILE_DIR:ca-hcp>")
endif()

# Test plugins: they exist to test the framework. Built into build/plugins.
foreach(pair IN ITEMS "test-mech;0" "test-tgf;1" "test-heal;2" "test-badabi;2")
  list(GET pair 0 name)
  list(GET pair 1 role)
  bct_plugin(${name} test_plugins.c)
  target_compile_definitions(${name} PRIVATE BCT_TEST_ROLE=${role} BCT_TEST_NAME="${name}")
endforeach()
target_compile_definitions(test-badabi PRIVATE BCT_TEST_BAD_ABI)

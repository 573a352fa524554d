# The test suite (ctest). One subdirectory per area; each adds its own tests.
set(BCT_TEST_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# Plugins built here test the framework; they are not installed.
set(BCT_PLUGIN_NO_INSTALL ON)
# tests/check.h, the one CHECK of every C test.
include_directories(${CMAKE_CURRENT_SOURCE_DIR})
add_subdirectory(plugins)
foreach(area framework healing tgf mechanics io reliability fit)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

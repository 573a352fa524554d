# bus/core: the layer every other one builds on, knowing nothing of LCM or
# HDF5. bctplugin (the plugin ABI support: params, outcome names, digests,
# output copies; linked into every plugin) and bcthost (config, plugin
# loading, the schedule, the in-process runner).
add_library(bctplugin STATIC params.c outcome.c digest.c output.c)
target_include_directories(bctplugin PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_library(bcthost STATIC config.c plugin_load.c schedule.c inproc.c)
target_include_directories(bcthost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${LTDL_INCLUDE})
target_link_libraries(bcthost PUBLIC bctplugin PkgConfig::GLIB ${LTDL_LIB} m)
target_compile_definitions(bcthost PRIVATE BCT_BUILD_PLUGIN_DIR="${BCT_PLUGIN_DIR}"
                                           BCT_INSTALL_PLUGIN_DIR="${BCT_INSTALL_PLUGIN_DIR}")

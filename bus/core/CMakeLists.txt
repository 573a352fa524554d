# bus/core: the layer every other one builds on, knowing nothing of LCM or
# HDF5. libbct (the SDK library: what bct_plugin.h declares, parameters,
# errors, outcome names; shared, linked by every plugin and every program),
# bctplugin (libbct plus digests and output copies, for the hosts) and
# bcthost (config, plugin loading, the schedule, the in-process runner).
add_library(libbct SHARED params.c outcome.c)
set_target_properties(libbct PROPERTIES OUTPUT_NAME bct VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR} C_VISIBILITY_PRESET hidden)
target_include_directories(libbct PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/bct>)
target_link_options(libbct PRIVATE -Wl,-z,defs)
add_library(bct::bct ALIAS libbct)

add_library(bctplugin STATIC digest.c output.c output_check.c)
target_link_libraries(bctplugin PUBLIC libbct)

add_library(bcthost STATIC config.c plugin_load.c schedule.c inproc.c)
target_include_directories(bcthost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${LTDL_INCLUDE})
target_link_libraries(bcthost PUBLIC bctplugin PkgConfig::GLIB ${LTDL_LIB} m)
target_compile_definitions(bcthost PRIVATE BCT_BUILD_PLUGIN_DIR="${BCT_PLUGIN_DIR}"
                                           BCT_INSTALL_PLUGIN_DIR="${BCT_INSTALL_PLUGIN_DIR}"
                                           BCT_PLUGIN_SUBDIR="${BCT_PLUGIN_SUBDIR}")
target_link_libraries(bcthost PUBLIC ${CMAKE_DL_LIBS})

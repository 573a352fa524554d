# bus/: the plugin ABI support library (no LCM, linked into every plugin) and
# libbctbus (typed LCM publish/subscribe, chunking, resend, heartbeats), plus
# the processes built on them: bct-component, bct-scheduler, bct.
add_library(bctplugin STATIC params.c)
target_include_directories(bctplugin PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_library(bctbus STATIC bus.c config.c)
target_include_directories(bctbus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bctbus PUBLIC bctmsg bctplugin PkgConfig::LCM PkgConfig::GLIB pthread)
target_sources(bctbus PRIVATE msgconv.c plugin_load.c proc.c)
target_include_directories(bctbus PUBLIC ${LTDL_INCLUDE})
target_link_libraries(bctbus PUBLIC ${LTDL_LIB})
target_compile_definitions(bctbus PRIVATE BCT_BUILD_PLUGIN_DIR="${BCT_PLUGIN_DIR}"
                                          BCT_INSTALL_PLUGIN_DIR="${BCT_INSTALL_PLUGIN_DIR}")

add_executable(bct-component component.c)
target_link_libraries(bct-component PRIVATE bctbus)

add_executable(bct-scheduler scheduler.c)
target_link_libraries(bct-scheduler PRIVATE bctbus)

add_executable(bct launcher.c)
target_link_libraries(bct PRIVATE bctbus)

# bus/: the plugin ABI support (bctplugin: params, digests, output copies, no LCM, linked
# into every plugin),
# the host side without LCM (bcthost: config, plugin loading, schedule,
# digests, the in-process runner), libbctbus (typed LCM publish/subscribe,
# chunking, resend, heartbeats), and the processes built on them:
# bct-component, bct-scheduler, bct.
add_library(bctplugin STATIC params.c outcome.c digest.c output.c)
target_include_directories(bctplugin PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_library(bcthost STATIC config.c plugin_load.c schedule.c inproc.c)
target_include_directories(bcthost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${LTDL_INCLUDE})
target_link_libraries(bcthost PUBLIC bctplugin PkgConfig::GLIB ${LTDL_LIB} m)
target_compile_definitions(bcthost PRIVATE BCT_BUILD_PLUGIN_DIR="${BCT_PLUGIN_DIR}"
                                           BCT_INSTALL_PLUGIN_DIR="${BCT_INSTALL_PLUGIN_DIR}")

add_library(bctbus STATIC bus.c msgconv.c proc.c)
target_include_directories(bctbus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bctbus PUBLIC bcthost bctmsg PkgConfig::LCM pthread)

# Checksummed HDF5 datasets and their verification: checkpoints and records.
add_library(bcth5check STATIC h5check.c)
target_include_directories(bcth5check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bcth5check PUBLIC ${HDF5_C_LIBRARIES})

# Checkpoints of components (HDF5), also read by bct run --resume.
add_library(bctckpt STATIC checkpoint.c)
target_include_directories(bctckpt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bctckpt PUBLIC bctplugin bcth5check ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES})

add_executable(bct-component component.c)
target_link_libraries(bct-component PRIVATE bctbus bctckpt)

add_executable(bct-scheduler scheduler.c)
target_link_libraries(bct-scheduler PRIVATE bctbus)

add_executable(bct launcher.c solo.c replay.c runlock.c runfiles.c)
target_link_libraries(bct PRIVATE bctbus bctrunrecord bctckpt)

add_executable(bct-monitor monitor.c)
target_link_libraries(bct-monitor PRIVATE bctbus bctrecord m)

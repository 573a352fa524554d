# bus/: the LCM layer. libbctbus (typed LCM publish/subscribe, chunking,
# resend, heartbeats) and the processes built on it: bct-component (the host
# of one plugin), bct-scheduler, bct-logger, bct-monitor and bct (the
# launcher). Below it: bus/core (no LCM, no HDF5) and plugins/io (records,
# checkpoints); nothing below includes anything from here.
add_subdirectory(core)

add_library(bctbus STATIC bus.c msgconv.c proc.c)
target_include_directories(bctbus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bctbus PUBLIC bcthost bctmsg bctcli PkgConfig::LCM pthread)

add_executable(bct-component component.c)
target_link_libraries(bct-component PRIVATE bctbus bctckpt)

add_executable(bct-scheduler scheduler.c)
target_link_libraries(bct-scheduler PRIVATE bctbus)

add_executable(bct launcher.c runlock.c runfiles.c)
target_link_libraries(bct PRIVATE bctbus bctlaunch bctckpt bctcli)

add_executable(bct-monitor monitor.c)
target_link_libraries(bct-monitor PRIVATE bctbus bctrecord m)

# bct-logger: the recorder process, the bus side of the run record.
add_executable(bct-logger logger.c)
target_link_libraries(bct-logger PRIVATE bctrunrecord bctbus)

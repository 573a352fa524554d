# bus/: the plugin ABI support library (no LCM, linked into every plugin) and
# libbctbus (typed LCM publish/subscribe, chunking, resend, heartbeats), plus
# the processes built on them: bct-component, bct-scheduler, bct.
add_library(bctplugin STATIC params.c)
target_include_directories(bctplugin PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

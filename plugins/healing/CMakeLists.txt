# plugins/healing: the thesis' CA (plugin ca-hcp) and the level-set wound
# front (plugin levelset). The same objects make the plugin modules and
# static libraries the tests and the benches link in-process.
# mechanisms.c (the candidate mechanisms, the run's seroma floor) serves both.
add_library(healing_mech_obj OBJECT mechanisms.c)
target_include_directories(healing_mech_obj PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(healing_mech_obj PUBLIC bctnum bctplugin PkgConfig::GSL)

set(CA_HCP_SOURCES ca_plugin.c ca_stages.c ca_band.c ca_reference.c)
# The diffusion rows vectorise at -O3 (same arithmetic order, no fast-math).
set_source_files_properties(ca_band.c PROPERTIES COMPILE_OPTIONS "-O3")
add_library(ca_hcp_obj OBJECT ${CA_HCP_SOURCES})
target_include_directories(ca_hcp_obj PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ca_hcp_obj PUBLIC bctnum bctplugin PkgConfig::GSL)

bct_plugin(ca-hcp $<TARGET_OBJECTS:ca_hcp_obj> $<TARGET_OBJECTS:healing_mech_obj>)
target_link_libraries(ca-hcp PRIVATE bctnum PkgConfig::GSL)

add_library(cahcp STATIC $<TARGET_OBJECTS:ca_hcp_obj> $<TARGET_OBJECTS:healing_mech_obj>)
target_include_directories(cahcp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cahcp PUBLIC bctnum bctplugin PkgConfig::GSL)

# levelset: the numerics (levelset.c) and the operations table; the static
# library holds the numerics only, so tests link it next to cahcp.
add_library(levelset_obj OBJECT levelset.c)
target_include_directories(levelset_obj PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(levelset_obj PUBLIC bctnum bctplugin PkgConfig::GSL)

bct_plugin(levelset levelset_plugin.c $<TARGET_OBJECTS:levelset_obj> $<TARGET_OBJECTS:healing_mech_obj>)
target_include_directories(levelset PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(levelset PRIVATE bctnum PkgConfig::GSL m)

add_library(lshealing STATIC $<TARGET_OBJECTS:levelset_obj>)
target_include_directories(lshealing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lshealing PUBLIC cahcp bctnum bctplugin PkgConfig::GSL m)

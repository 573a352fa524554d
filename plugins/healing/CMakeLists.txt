# plugins/healing: the thesis' CA (plugin ca-hcp). The same objects make the
# plugin module and a static library the tests and the bench link in-process.
set(CA_HCP_SOURCES ca_plugin.c ca_stages.c ca_band.c ca_reference.c mechanisms.c)
# The diffusion rows vectorise at -O3 (same arithmetic order, no fast-math).
set_source_files_properties(ca_band.c PROPERTIES COMPILE_OPTIONS "-O3")
add_library(ca_hcp_obj OBJECT ${CA_HCP_SOURCES})
target_include_directories(ca_hcp_obj PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ca_hcp_obj PUBLIC bctnum bctplugin PkgConfig::GSL)

bct_plugin(ca-hcp $<TARGET_OBJECTS:ca_hcp_obj>)
target_link_libraries(ca-hcp PRIVATE bctnum PkgConfig::GSL)

add_library(cahcp STATIC $<TARGET_OBJECTS:ca_hcp_obj>)
target_include_directories(cahcp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cahcp PUBLIC bctnum bctplugin PkgConfig::GSL)

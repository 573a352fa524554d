# plugins/io: the run record library (HDF5 + SWMR + XDMF sidecar) and the
# tools built on it, bct-plot (cairo PNG figures, PLY of the healed skin),
# bct-info (summary) and bct-compare (two records side by side).
add_library(bctrecord STATIC record.c record_read.c record_h5.c record_xdmf.c)
target_include_directories(bctrecord PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bctrecord PUBLIC bctplugin bctnum bcth5check ${HDF5_C_LIBRARIES})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bct_info.c)
  add_executable(bct-info bct_info.c)
  target_link_libraries(bct-info PRIVATE bctrecord)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bct_plot.c)
  # fontconfig (a dependency of cairo) only to free its caches at exit.
  pkg_check_modules(FONTCONFIG REQUIRED IMPORTED_TARGET fontconfig)
  # The axes library both figure tools draw with.
  add_library(bctplotaxes STATIC plot_axes.c)
  target_link_libraries(bctplotaxes PUBLIC PkgConfig::CAIRO m)
  add_executable(bct-plot bct_plot.c plot_outcome.c)
  target_link_libraries(bct-plot PRIVATE bctrecord bctplotaxes PkgConfig::FONTCONFIG)
  add_executable(bct-compare bct_compare.c)
  target_link_libraries(bct-compare PRIVATE bctrecord bctplotaxes PkgConfig::FONTCONFIG)
endif()

# bct-logger: the recorder process (bus side), written with the framework.
add_library(bctrunrecord STATIC run_record.c)
target_link_libraries(bctrunrecord PUBLIC bctrecord bcthost)
add_executable(bct-logger logger.c)
target_link_libraries(bct-logger PRIVATE bctrunrecord bctbus)

# Playback plugins (bct replay): recorded-mechanics, recorded-tgf, recorded-healing.
foreach(pair IN ITEMS "recorded-mechanics;0" "recorded-tgf;1" "recorded-healing;2")
  list(GET pair 0 name)
  list(GET pair 1 role)
  bct_plugin(${name} recorded.c)
  target_compile_definitions(${name} PRIVATE BCT_RECORDED_ROLE=${role} BCT_RECORDED_NAME="${name}")
  target_link_libraries(${name} PRIVATE bctrecord)
endforeach()

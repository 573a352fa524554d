# plugins/io: everything that reads and writes files around the models, with
# no LCM: checksummed HDF5 (h5check), component checkpoints, the run record
# library (HDF5 + SWMR + XDMF sidecar), the in-process run and the replay
# config, the playback plugins, the tools on records, bct-plot (cairo
# figures, PLY of the healed skin), bct-info (summary) and bct-compare (two
# records side by side), and fit/ (measured data, calibration, diagnosis).

# Checksummed HDF5 datasets and their verification: checkpoints and records.
add_library(bcth5check STATIC h5check.c)
target_include_directories(bcth5check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bcth5check PUBLIC ${HDF5_C_LIBRARIES})

# Checkpoints of components (HDF5), also read by bct run --resume.
add_library(bctckpt STATIC checkpoint.c)
target_include_directories(bctckpt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bctckpt PUBLIC bctplugin bcth5check ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES})

# The JSON files the tools write (bct compare --json, bct diagnose), through json-glib.
add_library(bctjson STATIC json_out.c)
target_include_directories(bctjson PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bctjson PUBLIC bctplugin PkgConfig::JSONGLIB)

add_library(bctrecord STATIC record.c record_read.c record_h5.c record_xdmf.c record_snapshot.c)
target_include_directories(bctrecord PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bctrecord PUBLIC bctplugin bctnum bcth5check ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES} PRIVATE bctversion)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bct_info.c)
  add_executable(bct-info bct_info.c)
  target_link_libraries(bct-info PRIVATE bctrecord bctcli)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bct_plot.c)
  # fontconfig (a dependency of cairo) only to free its caches at exit.
  pkg_check_modules(FONTCONFIG REQUIRED IMPORTED_TARGET fontconfig)
  # The axes library both figure tools draw with.
  add_library(bctplotaxes STATIC plot_axes.c)
  target_link_libraries(bctplotaxes PUBLIC bctcli PkgConfig::CAIRO m)
  target_include_directories(bctplotaxes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  add_executable(bct-plot bct_plot.c plot_outcome.c)
  target_link_libraries(bct-plot PRIVATE bctrecord bctplotaxes bctdata PkgConfig::FONTCONFIG)
  add_executable(bct-compare bct_compare.c)
  target_link_libraries(bct-compare PRIVATE bctrecord bctplotaxes bctjson PkgConfig::FONTCONFIG)
endif()

# The record a run writes (used by bct-logger on the bus and by the
# in-process run), and what the launcher needs without the bus: the
# in-process run (bct run --in-process) and the replay config.
add_library(bctrunrecord STATIC run_record.c)
target_link_libraries(bctrunrecord PUBLIC bctrecord bcthost)
add_library(bctlaunch STATIC solo.c replay.c)
target_link_libraries(bctlaunch PUBLIC bctrunrecord PkgConfig::GLIB)

# Playback plugins (bct replay): recorded-mechanics, recorded-tgf, recorded-healing.
foreach(pair IN ITEMS "recorded-mechanics;0" "recorded-tgf;1" "recorded-healing;2")
  list(GET pair 0 name)
  list(GET pair 1 role)
  bct_plugin(${name} recorded.c)
  target_compile_definitions(${name} PRIVATE BCT_RECORDED_ROLE=${role} BCT_RECORDED_NAME="${name}")
  target_link_libraries(${name} PRIVATE bctrecord)
endforeach()

add_subdirectory(fit)
add_subdirectory(surface)

# plugins/io/fit: measured data, calibration and diagnosis of the healing model
# (issue 8). Library bctfit (data reader, model runner, fitting, diagnosis)
# and the tools bct-synth, bct-fit, bct-diagnose (run as `bct synth` ...).
# The measured-data reader alone (CSV or HDF5), for every tool that reads
# measured points: bct fit, bct diagnose and bct plot --data.
add_library(bctdata STATIC data.c)
target_include_directories(bctdata PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bctdata PUBLIC bctplugin ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES} m)

add_library(bctfit STATIC model.c fit.c synth.c cli.c diagnose.c diagnose_out.c kinetics.c)
target_include_directories(bctfit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
# kinetics.c reads ca-hcp's physical rates (plugins/healing/ca_kinetics.h)
target_link_libraries(bctfit PUBLIC cahcp bctdata bcthost bctplugin bctcli bctjson PkgConfig::GSL PkgConfig::CAIRO
  ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES} m)

add_executable(bct-synth synth_main.c)
target_link_libraries(bct-synth PRIVATE bctfit)

add_executable(bct-diagnose diagnose_main.c)
pkg_check_modules(FONTCONFIG REQUIRED IMPORTED_TARGET fontconfig)
target_link_libraries(bct-diagnose PRIVATE bctfit PkgConfig::FONTCONFIG)

add_executable(bct-fit fit_main.c)
target_link_libraries(bct-fit PRIVATE bctfit)

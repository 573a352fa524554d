# plugins/io/surface: surface validation (issue 12). Library bctsurface
# (point clouds, FLANN k-d tree, normals, point-to-plane ICP, signed
# distances; the FE skin in-process, synthetic scans with a hidden cause,
# the diagnosis) and the tool bct-surface (`bct surface compare`,
# `synth`, `diagnose`). FLANN is
# found by its header and library, not its .pc, which points at the MPI
# build of HDF5 that the rest of bct must not see.
find_path(FLANN_INCLUDE flann/flann.h REQUIRED)
find_library(FLANN_LIB flann REQUIRED)

add_library(bctsurface STATIC cloud.c register.c surface_plot.c surface_fe.c surface_synth.c surface_diagnose.c
            surface_diag_out.c)
target_include_directories(bctsurface PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${FLANN_INCLUDE})
target_link_libraries(bctsurface PUBLIC bctplugin bcthost bctcli bctjson bctplotaxes ${FLANN_LIB} PkgConfig::GSL m)

add_executable(bct-surface surface_main.c)
target_link_libraries(bct-surface PRIVATE bctsurface bctrecord PkgConfig::GLIB PkgConfig::FONTCONFIG)

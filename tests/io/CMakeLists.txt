# tests/io: the run record library and the bct-plot / bct-info / bct-compare tools.
add_library(iosynth STATIC synth.c synth_outcome.c xdmf_check.c tooltest.c)
target_link_libraries(iosynth PUBLIC bctrecord PkgConfig::GLIB PkgConfig::CAIRO)

add_executable(test_record test_record.c)
target_link_libraries(test_record PRIVATE iosynth PkgConfig::GLIB)
add_test(NAME io_record COMMAND test_record ${CMAKE_CURRENT_BINARY_DIR}/work_record)
set_tests_properties(io_record PROPERTIES LABELS "io")

add_executable(test_kill test_kill.c)
target_link_libraries(test_kill PRIVATE iosynth)
add_test(NAME io_kill COMMAND test_kill ${CMAKE_CURRENT_BINARY_DIR}/work_kill)
set_tests_properties(io_kill PROPERTIES LABELS "io" TIMEOUT 120)

# Every write of a short run, killed and torn at a page boundary (defines
# pwrite, which libhdf5 then calls: -ldl for dlsym's RTLD_NEXT).
add_executable(test_kill_points test_kill_points.c)
target_link_libraries(test_kill_points PRIVATE iosynth ${CMAKE_DL_LIBS})
add_test(NAME io_kill_points COMMAND test_kill_points ${CMAKE_CURRENT_BINARY_DIR}/work_kill_points)
set_tests_properties(io_kill_points PROPERTIES LABELS "io" TIMEOUT 300)

add_executable(test_tools test_tools.c)
target_link_libraries(test_tools PRIVATE iosynth PkgConfig::CAIRO)
add_test(NAME io_tools COMMAND test_tools $<TARGET_FILE:bct-info> $<TARGET_FILE:bct-plot>
         $<TARGET_FILE:h5flip> $<TARGET_FILE:bct-fit> ${CMAKE_SOURCE_DIR}/examples/diagnose.ini
         ${CMAKE_CURRENT_BINARY_DIR}/work_tools)
set_tests_properties(io_tools PROPERTIES LABELS "io" TIMEOUT 120)

add_executable(test_resume test_resume.c)
target_link_libraries(test_resume PRIVATE iosynth)
add_test(NAME io_resume COMMAND test_resume ${CMAKE_CURRENT_BINARY_DIR}/work_resume)
set_tests_properties(io_resume PROPERTIES LABELS "io" TIMEOUT 120)

add_executable(test_outcome test_outcome.c)
target_link_libraries(test_outcome PRIVATE iosynth bcthost PkgConfig::CAIRO)
add_dependencies(test_outcome recorded-mechanics)
add_test(NAME io_outcome COMMAND test_outcome $<TARGET_FILE:bct-info> $<TARGET_FILE:bct-plot>
         ${CMAKE_CURRENT_BINARY_DIR}/work_outcome)
set_tests_properties(io_outcome PROPERTIES LABELS "io" TIMEOUT 120)

add_executable(test_compare test_compare.c)
target_link_libraries(test_compare PRIVATE iosynth)
add_test(NAME io_compare COMMAND test_compare $<TARGET_FILE:bct-compare>
         ${CMAKE_CURRENT_BINARY_DIR}/work_compare)
set_tests_properties(io_compare PROPERTIES LABELS "io" TIMEOUT 120)

# A full disk (a file size limit) at record creation and at a checkpoint.
add_executable(test_diskfull test_diskfull.c)
target_link_libraries(test_diskfull PRIVATE iosynth bctckpt)
add_test(NAME io_diskfull COMMAND test_diskfull ${CMAKE_CURRENT_BINARY_DIR}/work_diskfull)
set_tests_properties(io_diskfull PROPERTIES LABELS "io" TIMEOUT 60)

# The XDMF 3 sidecar read by meshio: lattice, cavity and fields of every step
# (skipped, exit 77, without Debian's python3-meshio and python3-h5py).
add_executable(xdmf_meshio xdmf_meshio.c)
target_link_libraries(xdmf_meshio PRIVATE iosynth)
add_test(NAME io_xdmf_meshio COMMAND xdmf_meshio ${CMAKE_CURRENT_SOURCE_DIR}/xdmf_meshio.py
         ${CMAKE_CURRENT_BINARY_DIR}/work_xdmf_meshio)
set_tests_properties(io_xdmf_meshio PROPERTIES LABELS "io" TIMEOUT 60 SKIP_RETURN_CODE 77)

# CF units on every dataset, the raw strain-energy unit, HDF5 dimension scales.
add_executable(test_units test_units.c)
target_link_libraries(test_units PRIVATE iosynth bctrunrecord ${HDF5_HL_LIBRARIES})
add_test(NAME io_units COMMAND test_units ${CMAKE_CURRENT_BINARY_DIR}/work_units)
set_tests_properties(io_units PROPERTIES LABELS "io" TIMEOUT 60)

# A live record (its writer appending): bct info, bct info --snapshot + h5dump, h5py SWMR.
add_executable(test_live test_live.c)
target_link_libraries(test_live PRIVATE iosynth)
add_test(NAME io_live COMMAND test_live $<TARGET_FILE:bct-info> ${CMAKE_CURRENT_BINARY_DIR}/work_live)
set_tests_properties(io_live PROPERTIES LABELS "io" TIMEOUT 60)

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
# kinetics.c reads ca-hcp's physical rates (plugins/common/ca_kinetics.h)
# OpenMP: an ensemble's seeds run on threads (model.c; the curves do not
# depend on the thread count: fit_threads)
find_package(OpenMP REQUIRED COMPONENTS C)
target_link_libraries(bctfit PUBLIC cahcp bctdata bcthost bctplugin bctcli bctjson PkgConfig::GSL PkgConfig::CAIRO
  ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES} OpenMP::OpenMP_C m)

add_executable(bct-synth synth_main.c)
target_link_libraries(bct-synth PRIVATE bctfit)

add_executable(bct-diagnose diagnose_main.c cohort.c cohort_serial.c)
pkg_check_modules(FONTCONFIG REQUIRED IMPORTED_TARGET fontconfig)
target_link_libraries(bct-diagnose PRIVATE bctfit PkgConfig::FONTCONFIG)

# bct diagnose --cohort on MPI ranks (issue 16): the same main and cohort
# code with cohort_mpi.c as the engine. Open MPI from Debian (libopenmpi-dev,
# openmpi-bin: .ci/setup installs them); -DBCT_MPI=OFF builds without it
# (the serial cohort stays, --ranks N > 1 then says what is missing).
# bct-mpi-local runs N local ranks in a private network namespace.
option(BCT_MPI "build bct-diagnose-mpi (needs an MPI library: Open MPI)" ON)
if(BCT_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  add_executable(bct-diagnose-mpi diagnose_main.c cohort.c cohort_mpi.c)
  target_link_libraries(bct-diagnose-mpi PRIVATE bctfit PkgConfig::FONTCONFIG MPI::MPI_C)
  configure_file(bct-mpi-local.sh ${BCT_BIN_DIR}/bct-mpi-local COPYONLY
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
endif()

add_executable(bct-fit fit_main.c)
target_link_libraries(bct-fit PRIVATE bctfit)

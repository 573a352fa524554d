# plugins/mechanics: see the issue that builds it.

# ---- finite-element mechanics (neohookean, linear-elastic) ----
# libbctfe: the FE code both plugins share; only the material law differs.
# LAPACK and BLAS: the dense near block of a re-solve (fe_sparse.c).
find_library(FE_LAPACK_LIB lapack REQUIRED)
find_library(FE_BLAS_LIB blas REQUIRED)
# OpenMP: threaded assembly and multigrid (deterministic: see fe_model.c, fe_mg.c).
find_package(OpenMP REQUIRED COMPONENTS C)
add_library(bctfe STATIC fe_mesh.c fe_law.c fe_sparse.c fe_mg.c fe_model.c fe_couple.c fe_healed.c fe_outcome.c fe_output.c fe_unload.c fe_plugin.c)
target_include_directories(bctfe PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${SUITESPARSE_INCLUDE} ${HDF5_INCLUDE_DIRS})
target_link_libraries(bctfe PUBLIC bctplugin bctnum PkgConfig::GSL ${HDF5_C_LIBRARIES}
  ${CHOLMOD_LIB} ${UMFPACK_LIB} ${SSCONFIG_LIB} ${FE_LAPACK_LIB} ${FE_BLAS_LIB} OpenMP::OpenMP_C m)
bct_plugin(neohookean neohookean.c)
target_link_libraries(neohookean PRIVATE bctfe)
bct_plugin(linear-elastic linear_elastic.c)
target_link_libraries(linear-elastic PRIVATE bctfe)

# ---- prescribed strain-energy patterns (owned by the healing issue) ----
bct_plugin(prescribed prescribed.c)
target_include_directories(prescribed PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(prescribed PRIVATE bctnum ${HDF5_C_LIBRARIES})

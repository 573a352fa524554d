# plugins/tgf: the TGF reaction-diffusion plugin `tgf-implicit` (thesis eq.
# 3.2/3.7) on the HCP lattice, implicit Euler + CHOLMOD. The sources form an
# object library so that tests and the bench link the very same code
# in-process.
add_library(tgfcore OBJECT tgf.c tgf_layer.c tgf_solver.c tgf_cg.c)
target_include_directories(tgfcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${SUITESPARSE_INCLUDE}
                           $<TARGET_PROPERTY:bctnum,INTERFACE_INCLUDE_DIRECTORIES>
                           $<TARGET_PROPERTY:bctplugin,INTERFACE_INCLUDE_DIRECTORIES>)
set(BCT_TGF_LIBS bctnum bctplugin ${CHOLMOD_LIB} ${SSCONFIG_LIB} m CACHE INTERNAL "")

bct_plugin(tgf-implicit $<TARGET_OBJECTS:tgfcore>)
target_link_libraries(tgf-implicit PRIVATE ${BCT_TGF_LIBS})

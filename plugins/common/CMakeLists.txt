# libbctnum: numeric pieces several plugins share (HCP lattice, cavity
# geometry, grid sampling, the CA's physical rates <-> lattice parameters that
# ca-hcp and the fitter share). Pure C + libm, no bus.
add_library(bctnum STATIC hcp.c cavity.c sample.c ca_kinetics.c)
target_include_directories(bctnum PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bctnum PUBLIC m bctplugin)

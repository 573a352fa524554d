# Surface registration (issue 12): bench_surface [N] on an N-point scan.
add_executable(bench_surface ${CMAKE_CURRENT_SOURCE_DIR}/bench_surface.c
               ${CMAKE_SOURCE_DIR}/tests/surface/breast_surface.c)
target_include_directories(bench_surface PRIVATE ${CMAKE_SOURCE_DIR}/tests/surface)
target_link_libraries(bench_surface PRIVATE bctsurface PkgConfig::GSL)

# The confusion table of bct surface diagnose:
# bench_surface_diag CONFIG NOISE_MM SEEDS [WORKDIR].
add_executable(bench_surface_diag ${CMAKE_CURRENT_SOURCE_DIR}/bench_surface_diag.c)
target_link_libraries(bench_surface_diag PRIVATE bctsurface PkgConfig::GLIB)
add_dependencies(bench_surface_diag neohookean)

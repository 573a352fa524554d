# Benchmarks: programs that print figures and never fail on time.
# One <area>.cmake per area adds its executables.
file(GLOB BCT_BENCH_PARTS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${BCT_BENCH_PARTS})
  include(${part})
endforeach()

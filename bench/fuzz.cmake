# Fuzzing (issue 7, bad input): the libFuzzer targets are built by
# bench/fuzz/run.sh with clang straight from the sources, whatever compiler
# this build uses, so nothing here joins the normal build. Targets:
#   cmake --build BUILD --target fuzz        60 s per target
#   cmake --build BUILD --target fuzz_merge  minimise the committed corpus
# ctest runs the short version (reliability.fuzz_short).
add_custom_target(fuzz COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh --time 60 ${CMAKE_BINARY_DIR}
                  DEPENDS bctmsg USES_TERMINAL)
add_custom_target(fuzz_merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh --merge ${CMAKE_BINARY_DIR}
                  DEPENDS bctmsg USES_TERMINAL)

# Generates C code for every msgtypes/*.lcm with lcm-gen at build time
# (never committed) and builds it into the static library bctmsg.
file(GLOB BCT_LCM_FILES ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(GEN_SOURCES)
foreach(f ${BCT_LCM_FILES})
  get_filename_component(base ${f} NAME_WE)
  list(APPEND GEN_SOURCES ${GEN_DIR}/bct_${base}.c)
  add_custom_command(
    OUTPUT ${GEN_DIR}/bct_${base}.c ${GEN_DIR}/bct_${base}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}
    COMMAND ${LCM_GEN} -c --c-cpath ${GEN_DIR} --c-hpath ${GEN_DIR} ${f}
    DEPENDS ${f}
    COMMENT "lcm-gen ${base}.lcm")
endforeach()
add_library(bctmsg STATIC ${GEN_SOURCES})
target_include_directories(bctmsg PUBLIC ${GEN_DIR})
target_link_libraries(bctmsg PUBLIC PkgConfig::LCM)
# lcm-gen output is not ours to lint.
target_compile_options(bctmsg PRIVATE -Wno-error -w)

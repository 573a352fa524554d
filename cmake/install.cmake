# install.cmake - what `cmake --install` puts where: the programs (bin/), the
# plugins (lib/bct/plugins), and the plugin SDK: libbct, include/bct/
# bct_plugin.h, bct.pc (pkg-config) and the CMake package (find_package(bct),
# target bct::bct, function bct_add_plugin). examples/plugin builds against it.
include(CMakePackageConfigHelpers)

foreach(prog bct bct-component bct-scheduler bct-logger bct-monitor bct-plot bct-info
             bct-compare bct-fit bct-diagnose bct-synth)
  if(TARGET ${prog})
    install(TARGETS ${prog} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

set_target_properties(libbct PROPERTIES EXPORT_NAME bct)
install(TARGETS libbct EXPORT bctTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bct)
install(FILES ${CMAKE_SOURCE_DIR}/bus/core/bct_plugin.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bct)

set(BCT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/bct)
install(EXPORT bctTargets NAMESPACE bct:: DESTINATION ${BCT_CMAKE_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/bctConfig.cmake.in
  ${CMAKE_BINARY_DIR}/bctConfig.cmake INSTALL_DESTINATION ${BCT_CMAKE_DIR}
  PATH_VARS BCT_PLUGIN_SUBDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/bctConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/bctConfig.cmake ${CMAKE_BINARY_DIR}/bctConfigVersion.cmake
        DESTINATION ${BCT_CMAKE_DIR})

# The .pc names its prefix relative to itself, so the SDK is relocatable.
file(RELATIVE_PATH BCT_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
configure_file(${CMAKE_CURRENT_LIST_DIR}/bct.pc.in ${CMAKE_BINARY_DIR}/bct.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/bct.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

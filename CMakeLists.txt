# bct top-level build: finds the libraries, generates the message code, builds
# the bus, the shared numeric library, the plugins, the tools, tests and benches.
cmake_minimum_required(VERSION 3.18)
project(bct VERSION 0.3.0 LANGUAGES C)
include(GNUInstallDirs)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Warnings are errors in CI (.ci/setup sets BCT_WERROR=ON); a user's build,
# Release included, never fails on a warning.
option(BCT_WERROR "treat compiler warnings as errors" OFF)
if(BCT_WERROR)
  add_compile_options(-Werror)
endif()
add_compile_definitions(_GNU_SOURCE)

# The version every tool prints (--version) and every record stores: the
# project's VERSION and the commit the build was configured from, "-dirty"
# with uncommitted changes, "unknown" outside a git checkout.
execute_process(COMMAND git describe --always --dirty
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE BCT_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE git_rc ERROR_QUIET)
if(NOT git_rc EQUAL 0 OR BCT_GIT_COMMIT STREQUAL "")
  set(BCT_GIT_COMMIT unknown)
endif()
# A new commit (or checkout) configures again, so the commit stays current.
execute_process(COMMAND git rev-parse --git-path logs/HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE git_log OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(git_log AND NOT IS_ABSOLUTE "${git_log}")
  set(git_log ${CMAKE_SOURCE_DIR}/${git_log})
endif()
if(git_log AND EXISTS "${git_log}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${git_log}")
endif()
configure_file(${CMAKE_SOURCE_DIR}/bus/core/bct_version.h.in ${CMAKE_BINARY_DIR}/generated/bct_version.h @ONLY)

option(BCT_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
if(BCT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
pkg_check_modules(GLIB REQUIRED IMPORTED_TARGET glib-2.0)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(JSONGLIB REQUIRED IMPORTED_TARGET json-glib-1.0)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_program(LCM_GEN lcm-gen REQUIRED)
find_path(LTDL_INCLUDE ltdl.h REQUIRED)
find_library(LTDL_LIB ltdl REQUIRED)
find_path(SUITESPARSE_INCLUDE cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIB cholmod REQUIRED)
find_library(UMFPACK_LIB umfpack REQUIRED)
find_library(SSCONFIG_LIB suitesparseconfig REQUIRED)

# Plugins land in one directory so the build tree runs without installing;
# bin/ and lib/bct/plugins are siblings in the build tree and in an install,
# so the programs find the plugins beside them (bus/core/plugin_load.c).
set(BCT_PLUGIN_SUBDIR lib/bct/plugins)
set(BCT_PLUGIN_DIR ${CMAKE_BINARY_DIR}/${BCT_PLUGIN_SUBDIR})
set(BCT_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_PREFIX}/${BCT_PLUGIN_SUBDIR})
set(BCT_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${BCT_BIN_DIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
# Installed programs and plugins find libbct.so relative to themselves, so
# an install works under any prefix (cmake --install build --prefix P).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
file(RELATIVE_PATH BCT_PLUGIN_TO_LIB /${BCT_PLUGIN_SUBDIR} /${CMAKE_INSTALL_LIBDIR})

# Helper: a plugin is a MODULE named exactly as in the config (ca-hcp.so).
# It links libbct (the SDK), exports only bct_plugin_entry (hidden
# visibility, and the static libraries it pulls in stay hidden too), and
# every symbol must resolve at link time (-z defs) and is bound at load
# (-z now), so a missing symbol is an error of the build, not of step 40.
# The same flags are what the installed SDK's bct_add_plugin uses
# (cmake/bctConfig.cmake.in).
set(BCT_PLUGIN_LINK_OPTIONS -Wl,-z,defs -Wl,-z,now -Wl,--exclude-libs,ALL)
function(bct_plugin name)
  add_library(${name} MODULE ${ARGN})
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${BCT_PLUGIN_DIR}
                                           C_VISIBILITY_PRESET hidden
                                           INSTALL_RPATH "$ORIGIN/${BCT_PLUGIN_TO_LIB}")
  target_link_libraries(${name} PRIVATE bctplugin)
  target_link_options(${name} PRIVATE ${BCT_PLUGIN_LINK_OPTIONS})
  if(NOT BCT_PLUGIN_NO_INSTALL)   # set by tests/ for the plugins that test the framework
    install(TARGETS ${name} LIBRARY DESTINATION ${BCT_PLUGIN_SUBDIR})
  endif()
endfunction()

add_subdirectory(msgtypes)
add_subdirectory(bus)
add_subdirectory(plugins)
add_subdirectory(bench)

include(cmake/install.cmake)

enable_testing()
add_subdirectory(tests)

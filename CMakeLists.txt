# bct top-level build: finds the libraries, generates the message code, builds
# the bus, the shared numeric library, the plugins, the tools, tests and benches.
cmake_minimum_required(VERSION 3.18)
project(bct C)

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

# Plugins land in one directory so the build tree runs without installing.
set(BCT_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/bct/plugins)
set(BCT_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_PREFIX}/lib/bct/plugins)
set(BCT_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${BCT_BIN_DIR})

# Helper: a plugin is a MODULE named exactly as in the config (ca-hcp.so).
function(bct_plugin name)
  add_library(${name} MODULE ${ARGN})
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${BCT_PLUGIN_DIR})
  target_link_libraries(${name} PRIVATE bctplugin)
endfunction()

add_subdirectory(msgtypes)
add_subdirectory(bus)
add_subdirectory(plugins)
add_subdirectory(bench)

enable_testing()
add_subdirectory(tests)

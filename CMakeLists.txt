cmake_minimum_required(VERSION 3.18)
project(nmc VERSION 0.1.0 LANGUAGES CXX)

option(NMC_BUILD_TESTS "Build the test suite" ON)
option(NMC_BUILD_TOOLS "Build the nmc command-line tool" ON)
option(NMC_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(NMC_WERROR "Treat warnings as errors" OFF)
option(NMC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(zstd REQUIRED)

# Warnings for our own targets only; never pushed onto consumers.
function(nmc_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
  if(NMC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Sanitizers for every target of this project (libraries, test support,
# tests, tools, fuzz drivers), so instrumented static libraries always link;
# directory scope, never exported to consumers.
if(NMC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer coverage instrumentation in every library the fuzz targets reach
# (tests/fuzz/CMakeLists.txt adds -fsanitize=fuzzer to the fuzzers themselves).
if(NMC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "NMC_BUILD_FUZZERS needs clang: configure with CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Code whose floating-point results are normative (the decoder's output):
# no contraction into FMA, no fast-math, whatever the compiler defaults to.
function(nmc_target_exact_fp target)
  target_compile_options(${target} PRIVATE -ffp-contract=off -fno-fast-math)
endfunction()

add_subdirectory(format)
add_subdirectory(codec)
add_subdirectory(remesh)
if(NMC_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(NMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/fuzz)  # fuzz targets' regression drivers (+ libFuzzer binaries with NMC_BUILD_FUZZERS)
endif()

install(EXPORT nmcTargets NAMESPACE nmc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nmc)
configure_package_config_file(cmake/nmcConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/nmcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nmc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/nmcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/nmcConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/nmcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nmc)

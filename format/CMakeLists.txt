# nmc::format — the container: status codes, the checked byte reader, chunks, checksums.
add_library(nmc_format STATIC
  src/status.cpp
  src/byte_io.cpp
  src/checksum.cpp
  src/container.cpp
)
add_library(nmc::format ALIAS nmc_format)
set_target_properties(nmc_format PROPERTIES EXPORT_NAME format)
target_include_directories(nmc_format PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(nmc_format PRIVATE zstd::libzstd_shared)
nmc_target_defaults(nmc_format)
nmc_target_exact_fp(nmc_format)
install(TARGETS nmc_format EXPORT nmcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

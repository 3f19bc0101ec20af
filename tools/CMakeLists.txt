find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_executable(nmc
  nmc/main.cpp
  nmc/cli.cpp
  nmc/pipeline.cpp
  nmc/cmd_check.cpp
  nmc/cmd_metro.cpp
  nmc/cmd_remesh.cpp
  nmc/cmd_encode.cpp
  nmc/cmd_decode.cpp
  nmc/cmd_info.cpp
  nmc/cmd_stream.cpp
  nmc/cmd_bench.cpp
)
target_link_libraries(nmc PRIVATE nmc_remesh CLI11::CLI11 nlohmann_json::nlohmann_json)
nmc_target_defaults(nmc)
install(TARGETS nmc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
# The benchmark's peer codecs: linked only into the nmc tool, never into a library.
find_package(draco REQUIRED)
find_package(meshoptimizer REQUIRED)

# Benchmark code (issue 7): peers, Bjøntegaard deltas, SVG plots, the nmc-curve hook.
add_library(nmc_bench STATIC
  nmc/bench/peers.cpp
  nmc/bench/bdrate.cpp
  nmc/bench/plot_svg.cpp
  nmc/bench/nmc_curve.cpp
)
target_include_directories(nmc_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/nmc)
target_link_libraries(nmc_bench PUBLIC nmc_remesh PRIVATE draco::draco meshoptimizer::meshoptimizer zstd::libzstd_shared)
nmc_target_defaults(nmc_bench)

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
target_link_libraries(nmc PRIVATE nmc_remesh nmc_bench CLI11::CLI11 nlohmann_json::nlohmann_json)
nmc_target_defaults(nmc)
install(TARGETS nmc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

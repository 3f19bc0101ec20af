# Fuzz targets (conventions practice 12), one file per entry point. Each is
# built twice:
#  - <name>_driver: the target + driver_main.cpp, with the project's compiler
#    and flags (ASan/UBSan when NMC_SANITIZE=ON); CTest replays the committed
#    seed corpus corpus/<name>/ and every crash ever found, crashes/<name>/.
#  - <name> (NMC_BUILD_FUZZERS=ON, clang only): the libFuzzer binary.
#    Configure with CXX=clang++ -DNMC_BUILD_FUZZERS=ON; see README.md.

# Test support (shapes, exact normal meshes) without Catch2.
add_library(nmc_fuzz_support STATIC ../support/shapes.cpp ../support/normal_mesh_fixture.cpp)
target_include_directories(nmc_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../support ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nmc_fuzz_support PUBLIC nmc_codec)
nmc_target_defaults(nmc_fuzz_support)

function(nmc_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name}_driver ${name}.cpp driver_main.cpp)
  target_link_libraries(${name}_driver PRIVATE nmc_fuzz_support ${F_LIBS})
  nmc_target_defaults(${name}_driver)
  add_test(NAME fuzz_corpus:${name}
    COMMAND ${name}_driver ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
  set_tests_properties(fuzz_corpus:${name} PROPERTIES TIMEOUT 600)
  if(NMC_BUILD_FUZZERS)
    add_executable(${name} ${name}.cpp)
    target_link_libraries(${name} PRIVATE nmc_fuzz_support ${F_LIBS})
    nmc_target_defaults(${name})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endif()
endfunction()

nmc_add_fuzzer(decode_fuzzer LIBS nmc_decoder)
nmc_add_fuzzer(stream_decode_fuzzer LIBS nmc_decoder)
nmc_add_fuzzer(roundtrip_fuzzer LIBS nmc_codec)
nmc_add_fuzzer(mesh_reader_fuzzer LIBS nmc_remesh)

# Seed corpus generator (not a test): make_fuzz_corpus tests/fuzz/corpus
add_executable(make_fuzz_corpus make_corpus.cpp)
target_link_libraries(make_fuzz_corpus PRIVATE nmc_fuzz_support)
nmc_target_defaults(make_fuzz_corpus)

find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(nmc_test_main OBJECT catch_main.cpp)
target_link_libraries(nmc_test_main PUBLIC Catch2::Catch2)

# Shapes generated in code (sphere, torus, genus-3, bumpy sphere, two components).
add_library(nmc_test_support STATIC support/shapes.cpp support/normal_mesh_fixture.cpp)
target_include_directories(nmc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(nmc_test_support PUBLIC nmc_codec)
nmc_target_defaults(nmc_test_support)

# nmc_add_test(NAME source... LIBS lib...): one executable per test file, so a
# broken test in one module does not stop the others from building.
function(nmc_add_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS} $<TARGET_OBJECTS:nmc_test_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 nmc_test_support ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    NMC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    NMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    NMC_BINARY_DIR="${PROJECT_BINARY_DIR}"
    $<$<TARGET_EXISTS:nmc>:NMC_EXE="$<TARGET_FILE:nmc>">)
  nmc_target_defaults(${name})
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES TIMEOUT 600)
endfunction()

nmc_add_test(test_status test_status.cpp LIBS nmc_format)
nmc_add_test(test_hierarchy test_hierarchy.cpp LIBS nmc_decoder)
nmc_add_test(test_transform test_transform.cpp LIBS nmc_codec)
nmc_add_test(test_metro test_metro.cpp LIBS nmc_remesh)
nmc_add_test(test_self_intersections test_self_intersections.cpp LIBS nmc_remesh)
nmc_add_test(test_surface_locator test_surface_locator.cpp LIBS nmc_remesh)
# Closest-face search of the remesher (remesh/src/input_tree.cpp) against CGAL's.
nmc_add_test(test_input_tree test_input_tree.cpp LIBS nmc_remesh)
if(TARGET nmc_bench)  # benchmark code lives with the tool
  nmc_add_test(test_bdrate test_bdrate.cpp LIBS nmc_bench)
endif()
nmc_add_test(test_normal_remesh test_normal_remesh.cpp LIBS nmc_remesh)
nmc_add_test(test_finest_fit test_finest_fit.cpp LIBS nmc_remesh)
nmc_add_test(test_fit_new_intersections test_fit_new_intersections.cpp LIBS nmc_remesh)
# The finest fit's normal equations against Eigen's product of A's triplets (remesh/src/fit_normal_equations.h).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
nmc_add_test(test_fit_normal_equations test_fit_normal_equations.cpp LIBS nmc_remesh Eigen3::Eigen)
# Stage 7 re-solve of the patches (remesh/src/patch_resolve.cpp).
nmc_add_test(test_patch_resolve test_patch_resolve.cpp LIBS nmc_remesh)
# Generated development shapes for tools/remesh-results.sh (not a test).
add_executable(make_remesh_shapes make_remesh_shapes.cpp)
target_link_libraries(make_remesh_shapes PRIVATE nmc_test_support nmc_remesh)
nmc_add_test(test_mesh_io test_mesh_io.cpp LIBS nmc_remesh)

# find_package(nmc) from a separate project against an installed tree.
add_test(NAME install_consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
nmc_add_test(test_byte_io test_byte_io.cpp LIBS nmc_format)
nmc_add_test(test_range_coder test_range_coder.cpp LIBS nmc_decoder)
nmc_add_test(test_zerotree test_zerotree.cpp LIBS nmc_codec)
nmc_add_test(test_codec_stream test_codec_stream.cpp LIBS nmc_codec)
nmc_add_test(test_progressive_quality test_progressive_quality.cpp LIBS nmc_remesh)
nmc_add_test(test_base_search test_base_search.cpp LIBS nmc_remesh)
# MAPS base domain; also unit-tests OpenMesh's collapse directly.
find_package(OpenMesh REQUIRED)
nmc_add_test(test_base_domain test_base_domain.cpp LIBS nmc_remesh OpenMeshCore)
target_compile_definitions(test_base_domain PRIVATE _USE_MATH_DEFINES)
# Edge flips of the base mesh (remesh/src/base_flips.cpp).
nmc_add_test(test_base_flips test_base_flips.cpp LIBS nmc_remesh)
# Base-vertex relocation (remesh/src/base_relocate.cpp).
nmc_add_test(test_base_relocate test_base_relocate.cpp LIBS nmc_remesh)
# Base edge splits (remesh/src/base_split.cpp).
nmc_add_test(test_base_split test_base_split.cpp LIBS nmc_remesh)
nmc_add_test(test_container test_container.cpp LIBS nmc_format)
nmc_add_test(test_base_mesh test_base_mesh.cpp LIBS nmc_decoder)
# Report tool for the MAPS base domain (not a test): bench_base_domain [--base N] [--vis PREFIX] meshes...
add_executable(bench_base_domain bench_base_domain.cpp)
target_link_libraries(bench_base_domain PRIVATE nmc_remesh nmc_test_support)
nmc_target_defaults(bench_base_domain)
# Where the normal remesh's error comes from, per sample (not a test; issues 4, 7): worst
# faces and samples, non-normal corners, flips, inverted pieces, patch area, level, base
# clusters, output-face categories (self-intersecting, long, crease, wild), worst patches.
add_executable(bench_error_sources bench_error_sources.cpp)
target_link_libraries(bench_error_sources PRIVATE nmc_remesh)
nmc_target_defaults(bench_error_sources)
# Where a coded mesh's high-rate bits go, by level, symbol kind and component, and
# each level's share of the error (not a test; issue 7): bench_coefficient_bits --base B --levels L mesh.off
add_executable(bench_coefficient_bits bench_coefficient_bits.cpp)
target_link_libraries(bench_coefficient_bits PRIVATE nmc_remesh)
nmc_target_defaults(bench_coefficient_bits)
# Decode-speed report against Draco (not a test; issue 6): bench_decode_speed FILE.nmc ORIGINAL [--repeats N]
if(TARGET nmc_bench)
  add_executable(bench_decode_speed bench_decode_speed.cpp)
  target_link_libraries(bench_decode_speed PRIVATE nmc_bench nmc_remesh)
  nmc_target_defaults(bench_decode_speed)
endif()
# Hostile .nmc and mesh input, table-driven (issue 8); runs the nmc executable too.
nmc_add_test(test_hostile_input test_hostile_input.cpp LIBS nmc_codec)
nmc_add_test(test_malformed_input test_malformed_input.cpp LIBS nmc_remesh)
# It runs the nmc executable (NMC_EXE), so nmc must be built first.
if(TARGET nmc)
  add_dependencies(test_malformed_input nmc)
  # `nmc remesh --report` end to end (issue 4 item 6).
  find_package(nlohmann_json REQUIRED)
  nmc_add_test(test_cli_remesh test_cli_remesh.cpp LIBS nmc_remesh nlohmann_json::nlohmann_json)
  add_dependencies(test_cli_remesh nmc)
endif()
# Self-intersecting pairs of a normal mesh by where they come from, and the whole-mesh test's
# cost, CGAL's Surface_mesh path against the manifold one (not a test; issue 4):
# bench_self_intersections [--input IN] [--repeats N] [--manifold-only] MESH...
add_executable(bench_self_intersections bench_self_intersections.cpp)
target_link_libraries(bench_self_intersections PRIVATE nmc_remesh)
nmc_target_defaults(bench_self_intersections)
# The untangling pass after stage 7 on a constructed level (remesh/src/finest_untangle.cpp).
nmc_add_test(test_finest_untangle test_finest_untangle.cpp LIBS nmc_remesh)

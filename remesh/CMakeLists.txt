# nmc::remesh — mesh I/O (own parsers) and validation, the distance meter (CGAL),
# and the normal-mesh remesher (OpenMesh, Eigen).
find_package(OpenMesh REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(OpenMP REQUIRED)  # the remesher's parallel loops

add_library(nmc_remesh STATIC
  src/remesh_placeholder.cpp
  src/mesh_io.cpp
  src/mesh_validate.cpp
  src/mesh_read_text.cpp
  src/mesh_read_off.cpp
  src/mesh_read_ply.cpp
  src/mesh_read_obj.cpp
  src/mesh_read_stl.cpp
  src/mesh_write.cpp
  src/metro.cpp
  src/self_intersections.cpp
  src/manifold_self_intersections.cpp
  src/maps_flatten.cpp
  src/base_deviation.cpp
  src/base_domain.cpp
  src/param_curves.cpp
  src/param_check.cpp
  src/base_edit.cpp
  src/base_flips.cpp
  src/base_relocate.cpp
  src/base_split.cpp
  src/param_visualize.cpp
  src/param_charts.cpp
  src/param_overlay.cpp
  src/surface_locator.cpp
  src/floater.cpp
  src/net_smoothing.cpp
  src/piercing.cpp
  src/patch_resolve.cpp
  src/input_tree.cpp
  src/normal_remesh.cpp
  src/finest_fit.cpp
  src/finest_untangle.cpp
  src/multilevel_fit.cpp
  src/fit_new_intersections.cpp
  src/fit_normal_equations.cpp
  src/remesh_pipeline.cpp
  src/encode_mesh.cpp
)
add_library(nmc::remesh ALIAS nmc_remesh)
set_target_properties(nmc_remesh PROPERTIES EXPORT_NAME remesh)
target_include_directories(nmc_remesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(nmc_remesh PUBLIC nmc_codec PRIVATE OpenMeshCore OpenMeshTools Eigen3::Eigen CGAL::CGAL)
# OpenMesh's headers use M_PI and friends.
target_compile_definitions(nmc_remesh PRIVATE _USE_MATH_DEFINES)
# OpenMP for the remesher's loops; Eigen stays serial inside them.
target_link_libraries(nmc_remesh PRIVATE OpenMP::OpenMP_CXX)
target_compile_definitions(nmc_remesh PRIVATE EIGEN_DONT_PARALLELIZE)
nmc_target_defaults(nmc_remesh)

install(TARGETS nmc_remesh EXPORT nmcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

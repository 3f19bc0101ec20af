# nmc::decoder — everything a decoder needs: format + predictor + inverse
# transform + coefficient decoder. Links neither OpenMesh nor Eigen.
add_library(nmc_decoder STATIC
  src/codec_version.cpp
  src/quantize.cpp
  src/range_coder.cpp
  src/zerotree_decoder.cpp
  src/hierarchy.cpp
  src/butterfly.cpp
  src/transform.cpp
  src/base_mesh.cpp
  src/base_refinement.cpp
  src/base_connectivity.cpp
  src/base_connectivity_coding.cpp
  src/base_connectivity_reorder.cpp
  src/base_positions.cpp
  src/stream_decoder.cpp
)
add_library(nmc::decoder ALIAS nmc_decoder)
set_target_properties(nmc_decoder PROPERTIES EXPORT_NAME decoder)
target_include_directories(nmc_decoder PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(nmc_decoder PUBLIC nmc_format)
target_link_libraries(nmc_decoder PRIVATE zstd::libzstd_shared)  # base mesh chunk
nmc_target_defaults(nmc_decoder)
nmc_target_exact_fp(nmc_decoder)

# nmc::codec — the decoder plus the forward transform and the encoder.
add_library(nmc_codec STATIC
  src/encoder.cpp
  src/prefix_nudge.cpp
  src/zerotree_encoder.cpp
  src/transform_analysis.cpp
  src/semi_regular_input.cpp
)
add_library(nmc::codec ALIAS nmc_codec)
set_target_properties(nmc_codec PROPERTIES EXPORT_NAME codec)
target_link_libraries(nmc_codec PUBLIC nmc_decoder)
nmc_target_defaults(nmc_codec)
nmc_target_exact_fp(nmc_codec)

install(TARGETS nmc_decoder nmc_codec EXPORT nmcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

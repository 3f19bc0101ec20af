// Peer codecs for the benchmark: Draco (google/draco) and meshoptimizer
// (zeux/meshoptimizer, + zstd), in-process, positions only.
#include "bench/peers.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <meshoptimizer.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace nmc::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Runs f `repeats` times (at least once) and returns the shortest wall time.
template <typename F>
double best_time(int repeats, F&& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < std::max(repeats, 1); ++i) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

std::unique_ptr<draco::Mesh> to_draco(const TriMesh& mesh) {
  auto out = std::make_unique<draco::Mesh>();
  const size_t n = mesh.points.size();
  out->set_num_points(static_cast<uint32_t>(n));
  draco::GeometryAttribute position;
  position.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  const int id = out->AddAttribute(position, true, static_cast<uint32_t>(n));
  draco::PointAttribute* attribute = out->attribute(id);
  for (size_t i = 0; i < n; ++i) {
    const float v[3] = {static_cast<float>(mesh.points[i].x), static_cast<float>(mesh.points[i].y),
                        static_cast<float>(mesh.points[i].z)};
    attribute->SetAttributeValue(draco::AttributeValueIndex(static_cast<uint32_t>(i)), v);
  }
  for (const Face& f : mesh.faces) {
    draco::Mesh::Face face;
    for (int c = 0; c < 3; ++c) face[c] = draco::PointIndex(f[c]);
    out->AddFace(face);
  }
  return out;
}

TriMesh from_draco(const draco::Mesh& mesh) {
  const draco::PointAttribute* position = mesh.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!position) throw std::runtime_error("draco: decoded mesh has no positions");
  TriMesh out;
  out.points.resize(mesh.num_points());
  for (uint32_t i = 0; i < mesh.num_points(); ++i) {
    float v[3];
    if (!position->ConvertValue<float>(position->mapped_index(draco::PointIndex(i)), 3, v))
      throw std::runtime_error("draco: cannot read a decoded position");
    out.points[i] = {v[0], v[1], v[2]};
  }
  out.faces.resize(mesh.num_faces());
  for (uint32_t f = 0; f < mesh.num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh.face(draco::FaceIndex(f));
    out.faces[f] = {face[0].value(), face[1].value(), face[2].value()};
  }
  return out;
}

// Little-endian byte packing of the meshopt container header.
template <typename T>
void put(std::vector<uint8_t>& out, T value) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}
template <typename T>
T get(const std::vector<uint8_t>& in, size_t& at) {
  if (at + sizeof(T) > in.size()) throw std::runtime_error("meshopt: truncated header");
  T value;
  std::memcpy(&value, in.data() + at, sizeof(T));
  at += sizeof(T);
  return value;
}

struct Quantized {
  uint16_t v[4];  // x, y, z, padding: meshopt's vertex codec wants a multiple of 4 bytes
};

std::vector<uint8_t> meshopt_encode(const TriMesh& mesh, int bits, bool with_zstd, int zstd_level) {
  const size_t nv = mesh.points.size();
  std::vector<unsigned int> indices;
  indices.reserve(mesh.faces.size() * 3);
  for (const Face& f : mesh.faces) indices.insert(indices.end(), f.begin(), f.end());
  meshopt_optimizeVertexCache(indices.data(), indices.data(), indices.size(), nv);

  // Quantize first (a user would), then reorder the quantized vertices.
  const BoundingBox box = bounding_box(mesh.points);
  const Vec3 extent = box.max - box.min;
  const double range = std::max({extent.x, extent.y, extent.z});
  const double levels = std::ldexp(1.0, bits) - 1;
  const float step = static_cast<float>(range > 0 ? range / levels : 1.0);
  const float origin[3] = {static_cast<float>(box.min.x), static_cast<float>(box.min.y), static_cast<float>(box.min.z)};
  std::vector<Quantized> q(nv);
  for (size_t i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double t = std::round((mesh.points[i][c] - origin[c]) / step);
      q[i].v[c] = static_cast<uint16_t>(std::clamp(t, 0.0, levels));
    }
    q[i].v[3] = 0;
  }
  std::vector<Quantized> fetched(nv);
  const size_t used = meshopt_optimizeVertexFetch(fetched.data(), indices.data(), indices.size(), q.data(), nv,
                                                  sizeof(Quantized));
  fetched.resize(used);

  std::vector<uint8_t> vbuf(meshopt_encodeVertexBufferBound(used, sizeof(Quantized)));
  vbuf.resize(meshopt_encodeVertexBuffer(vbuf.data(), vbuf.size(), fetched.data(), used, sizeof(Quantized)));
  std::vector<uint8_t> ibuf(meshopt_encodeIndexBufferBound(indices.size(), used));
  ibuf.resize(meshopt_encodeIndexBuffer(ibuf.data(), ibuf.size(), indices.data(), indices.size()));
  if (vbuf.empty() || ibuf.empty()) throw std::runtime_error("meshopt: encoding failed");

  std::vector<uint8_t> out;
  put<uint32_t>(out, static_cast<uint32_t>(used));
  put<uint32_t>(out, static_cast<uint32_t>(indices.size()));
  put<uint32_t>(out, static_cast<uint32_t>(vbuf.size()));
  for (float o : origin) put<float>(out, o);
  put<float>(out, step);
  out.insert(out.end(), vbuf.begin(), vbuf.end());
  out.insert(out.end(), ibuf.begin(), ibuf.end());
  if (!with_zstd) return out;
  std::vector<uint8_t> z(ZSTD_compressBound(out.size()));
  const size_t zn = ZSTD_compress(z.data(), z.size(), out.data(), out.size(), zstd_level);
  if (ZSTD_isError(zn)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(zn));
  z.resize(zn);
  return z;
}

TriMesh meshopt_decode(const std::vector<uint8_t>& file, bool with_zstd) {
  std::vector<uint8_t> plain;
  const std::vector<uint8_t>* in = &file;
  if (with_zstd) {
    const unsigned long long size = ZSTD_getFrameContentSize(file.data(), file.size());
    if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) throw std::runtime_error("zstd: bad frame");
    plain.resize(size);
    const size_t n = ZSTD_decompress(plain.data(), plain.size(), file.data(), file.size());
    if (ZSTD_isError(n) || n != size) throw std::runtime_error("zstd: decompression failed");
    in = &plain;
  }
  size_t at = 0;
  const uint32_t nv = get<uint32_t>(*in, at), ni = get<uint32_t>(*in, at), vbytes = get<uint32_t>(*in, at);
  float origin[3];
  for (float& o : origin) o = get<float>(*in, at);
  const float step = get<float>(*in, at);
  if (at + vbytes > in->size()) throw std::runtime_error("meshopt: truncated vertex stream");
  std::vector<Quantized> q(nv);
  if (meshopt_decodeVertexBuffer(q.data(), nv, sizeof(Quantized), in->data() + at, vbytes) != 0)
    throw std::runtime_error("meshopt: vertex decoding failed");
  at += vbytes;
  std::vector<unsigned int> indices(ni);
  if (meshopt_decodeIndexBuffer(indices.data(), ni, sizeof(unsigned int), in->data() + at, in->size() - at) != 0)
    throw std::runtime_error("meshopt: index decoding failed");
  TriMesh out;
  out.points.resize(nv);
  for (uint32_t i = 0; i < nv; ++i)
    out.points[i] = {origin[0] + q[i].v[0] * static_cast<double>(step), origin[1] + q[i].v[1] * static_cast<double>(step),
                     origin[2] + q[i].v[2] * static_cast<double>(step)};
  out.faces.resize(ni / 3);
  for (size_t f = 0; f < ni / 3; ++f) out.faces[f] = {indices[3 * f], indices[3 * f + 1], indices[3 * f + 2]};
  return out;
}

}  // namespace

CodecPoint draco_point(const TriMesh& mesh, int quantization_bits, int level, int timing_repeats) {
  CodecPoint p;
  p.codec = "draco-cl" + std::to_string(level);
  p.setting = "q=" + std::to_string(quantization_bits);
  const std::unique_ptr<draco::Mesh> input = to_draco(mesh);
  draco::EncoderBuffer buffer;
  p.encode_s = best_time(timing_repeats, [&] {
    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, quantization_bits);
    encoder.SetSpeedOptions(10 - level, 10 - level);
    buffer.Clear();
    const draco::Status status = encoder.EncodeMeshToBuffer(*input, &buffer);
    if (!status.ok()) throw std::runtime_error("draco: " + status.error_msg_string());
  });
  p.bytes = buffer.size();
  std::unique_ptr<draco::Mesh> decoded;
  p.decode_s = best_time(timing_repeats, [&] {
    draco::DecoderBuffer in;
    in.Init(buffer.data(), buffer.size());
    draco::Decoder decoder;
    auto result = decoder.DecodeMeshFromBuffer(&in);
    if (!result.ok()) throw std::runtime_error("draco: " + result.status().error_msg_string());
    decoded = std::move(result).value();
  });
  p.decoded = from_draco(*decoded);
  return p;
}

CodecPoint meshopt_point(const TriMesh& mesh, int bits, bool with_zstd, int zstd_level, int timing_repeats) {
  if (bits < 1 || bits > 16) throw std::runtime_error("meshopt: bits must be in 1..16");
  CodecPoint p;
  p.codec = with_zstd ? "meshopt+zstd" : "meshopt";
  p.setting = "q=" + std::to_string(bits);
  std::vector<uint8_t> file;
  p.encode_s = best_time(timing_repeats, [&] { file = meshopt_encode(mesh, bits, with_zstd, zstd_level); });
  p.bytes = file.size();
  p.decode_s = best_time(timing_repeats, [&] { p.decoded = meshopt_decode(file, with_zstd); });
  return p;
}

std::vector<PeerJob> peer_jobs(const PeerOptions& o) {
  std::vector<PeerJob> jobs;
  for (int level : o.draco_levels)
    for (int q : o.draco_bits)
      jobs.push_back({"draco-cl" + std::to_string(level), "q=" + std::to_string(q),
                      [=](const TriMesh& m) { return draco_point(m, q, level, o.timing_repeats); }});
  for (int zstd = 0; zstd < 2; ++zstd) {
    if (zstd ? !o.meshopt_zstd : !o.meshopt_raw) continue;
    for (int q : o.meshopt_bits)
      jobs.push_back({zstd ? "meshopt+zstd" : "meshopt", "q=" + std::to_string(q), [=](const TriMesh& m) {
                        return meshopt_point(m, q, zstd != 0, o.zstd_level, o.timing_repeats);
                      }});
  }
  return jobs;
}

}  // namespace nmc::bench

// The modified Butterfly predictor and the coarse-level edge normal and frame
// (spec/03-predictor-transform.md §3–§4). Normative and bit-exact: binary64,
// the evaluation order written here, -ffp-contract=off, no libm beyond sqrt
// (correctly rounded by IEEE-754); the K ≥ 5 weights are tabulated.
//
// Predictor: D. Zorin, P. Schröder, W. Sweldens, "Interpolating Subdivision
// for Meshes with Arbitrary Topology", SIGGRAPH 1996 — regular stencil
// (1/2, 1/8, −1/16; the 10-point form with w = 0), extraordinary stencils for
// one irregular end, the average of both when both ends are irregular.
// Normal: I. Guskov, K. Vidimce, W. Sweldens, P. Schröder, "Normal Meshes",
// SIGGRAPH 2000, which only asks for a normal "computed from the coarser
// level points"; nmc's choice is the area-weighted normal of the edge's two
// faces (design notes §6).
#include <cfloat>
#include <cmath>

#include "butterfly_impl.h"

namespace nmc {
namespace {

// s_j for K = 3 and K = 4 (ZSS96 special cases; the general formula is wrong there).
constexpr double kWeights3[3] = {0x1.aaaaaaaaaaaabp-2, -0x1.5555555555555p-4, -0x1.5555555555555p-4};  // 5/12, −1/12, −1/12
constexpr double kWeights4[4] = {0x1.8p-2, 0.0, -0x1.0p-3, 0.0};  // 3/8, 0, −1/8, 0

// s_j = (1/4 + cos(2πj/K) + ½·cos(4πj/K)) / K for K = 5..kMaxValence, j =
// 0..⌊K/2⌋ (s_j = s_{K−j}), each the binary64 nearest to the exact value.
// Generated once with mpmath at 60 digits (generator in spec/03, appendix A).
// The K = 6 row is never used: valence-6 ends take the regular stencil.
constexpr double kWeightsHalf[] = {
    // K = 5
    0x1.6666666666666p-2, 0x1.fa4b1f1e64219p-6, -0x1.4b5f949465d53p-4,
    // K = 6
    0x1.2aaaaaaaaaaabp-2, 0x1.5555555555555p-4, -0x1.5555555555555p-4, -0x1.5555555555555p-5,
    // K = 7
    0x1.0000000000000p-2, 0x1.be03574c42a6fp-4, -0x1.ef0981f32da82p-5, -0x1.8cfd2ca557a5cp-5,
    // K = 8
    0x1.c000000000000p-3, 0x1.ea09e667f3bcdp-4, -0x1.0000000000000p-5, -0x1.d413cccfe7799p-5, -0x1.0000000000000p-5,
    // K = 9
    0x1.8e38e38e38e39p-3, 0x1.f5ed7f40ee25fp-4, -0x1.50678fb033430p-8, -0x1.c71c71c71c71cp-5, -0x1.172361e12b38cp-5,
    // K = 10
    0x1.6666666666666p-3, 0x1.f10f5ede98bfdp-4, 0x1.fa4b1f1e64219p-7, -0x1.7bb85756cb193p-5, -0x1.4b5f949465d53p-5, -0x1.999999999999ap-6,
    // K = 11
    0x1.45d1745d1745dp-3, 0x1.e3af9443f0f91p-4, 0x1.f769ab1e854a2p-6, -0x1.15158f2c96abep-5, -0x1.6280f28b05ebdp-5, -0x1.ae40ca336d164p-6,
    // K = 12
    0x1.2aaaaaaaaaaabp-3, 0x1.d2451f03addc7p-4, 0x1.5555555555555p-5, -0x1.5555555555555p-6, -0x1.5555555555555p-5, -0x1.f3bf26b9621c7p-6, -0x1.5555555555555p-6,
    // K = 13
    0x1.13b13b13b13b1p-3, 0x1.bf3f7f5c1b70dp-4, 0x1.93c761646bd28p-5, -0x1.21b479dcb832cp-7, -0x1.2dc17150fb86bp-5, -0x1.1428fede32026p-5, -0x1.5ea28f3b53293p-6,
    // K = 14
    0x1.0000000000000p-3, 0x1.abf2c0f779d58p-4, 0x1.be03574c42a6fp-5, 0x1.9c9fbfab2bc99p-10, -0x1.ef0981f32da82p-6, -0x1.1ba5eda328770p-5, -0x1.8cfd2ca557a5cp-6, -0x1.2492492492492p-6,
    // K = 15
    0x1.ddddddddddddep-4, 0x1.9915885915845p-4, 0x1.d96cb41426d34p-5, 0x1.51876a1442c11p-7, -0x1.774e2815f06c7p-6, -0x1.1111111111111p-5, -0x1.b9d4c61b32719p-6, -0x1.2869e9ff3bd3ep-6,
    // K = 16
    0x1.c000000000000p-4, 0x1.8705d81391596p-4, 0x1.ea09e667f3bcdp-5, 0x1.1dd44402f6d96p-6, -0x1.0000000000000p-6, -0x1.f1e810d2de52fp-6, -0x1.d413cccfe7799p-6, -0x1.4803937e5dec0p-6, -0x1.0000000000000p-6,
    // K = 17
    0x1.a5a5a5a5a5a5ap-4, 0x1.75ef61ff39d18p-4, 0x1.f2d133711c782p-5, 0x1.7c210b13ea799p-6, -0x1.1f9f58ee43e52p-7, -0x1.b0829bb764bfap-6, -0x1.d7baed383368dp-6, -0x1.6bacb57178cc0p-6, -0x1.01125a6623141p-6,
    // K = 18
    0x1.8e38e38e38e39p-4, 0x1.65e147a8b7b35p-4, 0x1.f5ed7f40ee25fp-5, 0x1.c71c71c71c71cp-6, -0x1.50678fb033430p-9, -0x1.662adc84e228fp-6, -0x1.c71c71c71c71cp-6, -0x1.86af977351f9cp-6, -0x1.172361e12b38cp-6, -0x1.c71c71c71c71cp-7,
    // K = 19
    0x1.79435e50d7943p-4, 0x1.56daa3d50d89cp-4, 0x1.f4f483e0712abp-5, 0x1.01036f0d2da28p-5, 0x1.809550c6187bcp-9, -0x1.18e871f9f5100p-6, -0x1.a6d31caf246a9p-6, -0x1.940e6f157deefp-6, -0x1.32fbf07d79d9bp-6, -0x1.c65bdb5ba96c3p-7,
    // K = 20
    0x1.6666666666666p-4, 0x1.48d1d8d39b954p-4, 0x1.f10f5ede98bfdp-5, 0x1.17dec2bbab33bp-5, 0x1.fa4b1f1e64219p-8, -0x1.999999999999ap-7, -0x1.7bb85756cb193p-6, -0x1.93497b6ceede9p-6, -0x1.4b5f949465d53p-6, -0x1.e5dd411812225p-7, -0x1.999999999999ap-7,
    // K = 21
    0x1.5555555555555p-4, 0x1.3bb8d8ce77186p-4, 0x1.eb18325281998p-5, 0x1.29578f882c6f5p-5, 0x1.843f0f2270df8p-7, -0x1.08c613db48648p-7, -0x1.4a0656a21e702p-6, -0x1.8618618618618p-6, -0x1.5bb87a4e995f1p-6, -0x1.08a8c86e3a6e8p-6, -0x1.975428b0d9781p-7,
    // K = 22
    0x1.45d1745d1745dp-4, 0x1.2f7fa7fd16041p-4, 0x1.e3af9443f0f91p-5, 0x1.3670d8226dd08p-5, 0x1.f769ab1e854a2p-7, -0x1.047370527cb62p-8, -0x1.15158f2c96abep-6, -0x1.6f090fb161f72p-6, -0x1.6280f28b05ebdp-6, -0x1.1da31ea1be2fap-6, -0x1.ae40ca336d164p-7, -0x1.745d1745d1746p-7,
    // K = 23
    0x1.37a6f4de9bd38p-4, 0x1.2415d13b9fb5fp-4, 0x1.db4c05c9eec43p-5, 0x1.3fff7e22ede6cp-5, 0x1.2c6a30462fbb0p-6, -0x1.d58bf167135bep-13, -0x1.bec3843d51052p-7, -0x1.50c07eae8c57ep-6, -0x1.5ffc431e5fe64p-6, -0x1.2e0608bc1798fp-6, -0x1.d05b984b527a8p-7, -0x1.7151ec36f7a41p-7,
    // K = 24
    0x1.2aaaaaaaaaaabp-4, 0x1.196b393d1a1cep-4, 0x1.d2451f03addc7p-5, 0x1.46b144454d288p-5, 0x1.5555555555555p-6, 0x1.9e00f313934cap-9, -0x1.5555555555555p-7, -0x1.2d9fb1bf2377dp-6, -0x1.5555555555555p-6, -0x1.380d333544fbbp-6, -0x1.f3bf26b9621c7p-7, -0x1.82454dda19754p-7, -0x1.5555555555555p-7,
    // K = 25
    0x1.1eb851eb851ecp-4, 0x1.0f7090b9f09f0p-4, 0x1.c8dba82ea2290p-5, 0x1.4b1377433aeeap-5, 0x1.777ae72f436eep-6, 0x1.9508e5b1e9b47p-8, -0x1.e06c49d86ebe2p-8, -0x1.07a1a1f00b348p-6, -0x1.4411df08bd92ep-6, -0x1.3b4da4bf27c37p-6, -0x1.091943a9eb10fp-6, -0x1.9d427f5d1e894p-7, -0x1.51ef156f7c696p-7,
    // K = 26
    0x1.13b13b13b13b1p-4, 0x1.06178c5db57d5p-4, 0x1.bf3f7f5c1b70dp-5, 0x1.4d98cba4d6d86p-5, 0x1.93c761646bd28p-6, 0x1.224faef03ebcbp-7, -0x1.21b479dcb832cp-8, -0x1.c0add9affc0e0p-7, -0x1.2dc17150fb86bp-6, -0x1.3828548de593dp-6, -0x1.1428fede32026p-6, -0x1.bae6e507f4fa8p-7, -0x1.5ea28f3b53293p-7, -0x1.3b13b13b13b14p-7,
    // K = 27
    0x1.097b425ed097bp-4, 0x1.faa5f403aae41p-5, 0x1.b593e9af2301bp-5, 0x1.4e9e54d5f4194p-5, 0x1.ab0cd732d7221p-6, 0x1.6fae11840253ap-7, -0x1.c08a14eaef040p-10, -0x1.71dee199b0e8ap-7, -0x1.13d370a5e9463p-6, -0x1.2f684bda12f68p-6, -0x1.1a5c059a50104p-6, -0x1.d637e194a23a9p-7, -0x1.742f2d2c39a11p-7, -0x1.378edc5b77b44p-7,
    // K = 28
    0x1.0000000000000p-4, 0x1.ea2d833917b38p-5, 0x1.abf2c0f779d58p-5, 0x1.4e6fa09f13ad9p-5, 0x1.be03574c42a6fp-6, 0x1.b3823e7e1fda4p-7, 0x1.9c9fbfab2bc99p-11, -0x1.2492492492492p-7, -0x1.ef0981f32da82p-7, -0x1.220378923332fp-6, -0x1.1ba5eda328770p-6, -0x1.ec30313c39f19p-7, -0x1.8cfd2ca557a5cp-7, -0x1.412d62599abddp-7, -0x1.2492492492492p-7,
    // K = 29
    0x1.ee58469ee5847p-5, 0x1.daafb57340467p-5, 0x1.a26ecdecda8d4p-5, 0x1.4d4a114d6719bp-5, 0x1.cd4aaba9aa015p-6, 0x1.eeb35decc2c74p-7, 0x1.92b4cf9a6462ep-9, -0x1.b3fecf11eaa38p-8, -0x1.b3b60aeb8c09bp-7, -0x1.10f48307f9698p-6, -0x1.185e1b97c0b8dp-6, -0x1.fb4165f6ee96bp-7, -0x1.a51277c22f029p-7, -0x1.5288eb31d6eaep-7, -0x1.2111507b987c9p-7,
    // K = 30
    0x1.ddddddddddddep-5, 0x1.cc1877cc9779fp-5, 0x1.9915885915845p-5, 0x1.4b5f949465d53p-5, 0x1.d96cb41426d34p-6, 0x1.1111111111111p-6, 0x1.51876a1442c11p-8, -0x1.25eb34c1749e8p-8, -0x1.774e2815f06c7p-7, -0x1.fa4b1f1e64219p-7, -0x1.1111111111111p-6, -0x1.0171c67063498p-6, -0x1.b9d4c61b32719p-7, -0x1.675584bda9d25p-7, -0x1.2869e9ff3bd3ep-7, -0x1.1111111111111p-7,
    // K = 31
    0x1.ce739ce739ce7p-5, 0x1.be558eb67dce8p-5, 0x1.8ff0664e7e573p-5, 0x1.48d8d3c750a55p-5, 0x1.e2dfecff27527p-6, 0x1.27513d04116b1p-6, 0x1.ccb5c46ee2bebp-8, -0x1.3fd2d138e98dbp-9, -0x1.3b158fbc562bfp-7, -0x1.cecbc90eb8c19p-7, -0x1.06615ccbac1e0p-6, -0x1.019da569767b6p-6, -0x1.c9bde1a735668p-7, -0x1.7c6374e3b902bp-7, -0x1.3682dd704e5c7p-7, -0x1.0da74dbebe59bp-7,
    // K = 32
    0x1.c000000000000p-5, 0x1.b1566dbc851aap-5, 0x1.8705d81391596p-5, 0x1.45d6f695d25fep-5, 0x1.ea09e667f3bcdp-6, 0x1.3a7c29002be70p-6, 0x1.1dd44402f6d96p-7, -0x1.140fb0fdba40dp-11, -0x1.0000000000000p-7, -0x1.a0cc7ed67604cp-7, -0x1.f1e810d2de52fp-7, -0x1.fcd67c6b42642p-7, -0x1.d413cccfe7799p-7, -0x1.8f7dafec5ee95p-7, -0x1.4803937e5dec0p-7, -0x1.134c3d0bc2c1ap-7, -0x1.0000000000000p-7,
};

constexpr int half_row_offset(int K) {
  int o = 0;
  for (int k = 5; k < K; ++k) o += k / 2 + 1;
  return o;
}
static_assert(sizeof(kWeightsHalf) / sizeof(double) == static_cast<size_t>(half_row_offset(kMaxValence + 1)),
              "Butterfly weight table size does not match kMaxValence");

// Weight row of valence K, indexed by j ≤ ⌊K/2⌋ for K ≥ 5, by j < K below.
inline const double* weight_row(int K) {
  return K == 3 ? kWeights3 : (K == 4 ? kWeights4 : kWeightsHalf + half_row_offset(K));
}

}  // namespace

namespace detail {

// 3/4·v + Σ_{j=0}^{K−1} s_j·r_j, r_0 = ring[pos] (the other end of the edge),
// r_j = ring[(pos + j) mod K] counter-clockwise; summed left to right.
Vec3 extraordinary_end(const Level& level, const Vec3* P, uint32_t v, uint32_t pos) {
  const int K = static_cast<int>(level.valence(v));
  const uint32_t* r = level.ring_of(v);
  const double* s = weight_row(K);
  const bool half = K >= 5;
  Vec3 acc = P[v] * 0.75;
  uint32_t idx = pos;
  for (int j = 0; j < K; ++j) {
    const double w = half ? s[j <= K / 2 ? j : K - j] : s[j];
    acc = acc + P[r[idx]] * w;
    if (++idx == static_cast<uint32_t>(K)) idx = 0;
  }
  return acc;
}

}  // namespace detail

double butterfly_weight(int valence, int j) {
  if (valence < 3 || valence > kMaxValence || j < 0 || j >= valence) return 0.0;
  const double* s = weight_row(valence);
  return valence >= 5 ? s[j <= valence / 2 ? j : valence - j] : s[j];
}

Vec3 butterfly_predict(const Level& level, const std::vector<Vec3>& P, uint32_t edge) {
  return detail::predict(level, P.data(), edge);
}

Vec3 edge_normal(const Level& level, const std::vector<Vec3>& P, uint32_t edge) {
  return detail::normal(level, P.data(), edge);
}

Frame edge_frame(const Level& level, const std::vector<Vec3>& P, uint32_t edge) {
  return detail::frame(level, P.data(), edge);
}

}  // namespace nmc

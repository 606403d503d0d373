// What the force pass's lanes way needs of a lane width besides the law's
// arithmetic (lanes.hpp): loads by index, a flag as a mask, a mask as bits,
// the records' stores, the packed store of the lanes in reach. One kit per
// width, so that each kernel (force_pass_impl.hpp: dense_chunk, screen_live,
// wall_chunk) is written once over a kit:
//   Kit1          one lane, the scalar code (D = double);
//   Kit4          four lanes (AVX2);
//   Kit8          eight lanes (AVX-512 F/DQ/VL);
//   KitTwice<K>   two groups of K's lanes at once (KitTwice<Kit8>: sixteen),
//                 which gives the core two independent chains of the law's
//                 square root and division to overlap.
// Each lane runs the scalar code's operations, so every width gives the
// same bits.
#pragma once

#include <algorithm>
#include <cstdint>

#include "wetsilo/contact/history.hpp"
#include "wetsilo/core/vec.hpp"
#include "wetsilo/sim/force_pass.hpp"
#include "wetsilo/sim/lanes.hpp"

namespace wetsilo::force_detail {

using ChunkEntry = PairRecord;

#if defined(__AVX2__)
// kPack4[mask]: the 32-bit lanes whose bit is set in mask, moved to the
// front in order (the others follow, unused): a shuffle control per mask.
struct Pack4Table {
  alignas(16) std::int32_t lanes[16][4];
  constexpr Pack4Table() : lanes{} {
    for (int mask = 0; mask < 16; ++mask) {
      int n = 0;
      for (int l = 0; l < 4; ++l)
        if (mask >> l & 1) lanes[mask][n++] = l;
      for (int l = n; l < 4; ++l) lanes[mask][l] = 0;
    }
  }
};
inline constexpr Pack4Table kPack4Table{};
inline constexpr const std::int32_t (&kPack4)[16][4] = kPack4Table.lanes;
inline __m128i pack4(__m128i v, __m128i perm) {
  return _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(v), perm));
}
// The indices k + l of the lanes l whose bit is set in hit, in order, stored
// at out (four are written: out has room for 3 more); returns how many.
inline std::uint32_t append_hits(std::uint32_t* out, std::uint32_t k, int hit) {
  const __m128i perm = _mm_load_si128(reinterpret_cast<const __m128i*>(kPack4[hit]));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                   pack4(_mm_add_epi32(_mm_set1_epi32(static_cast<int>(k)), _mm_setr_epi32(0, 1, 2, 3)), perm));
  return static_cast<std::uint32_t>(__builtin_popcount(static_cast<unsigned>(hit)));
}
// x and y of the four Vecs a[q[0..3]], from their (x, y) pairs.
inline void load_xy4(const Vec* a, const std::uint32_t* q, __m256d& x4, __m256d& y4) {
  const __m256d t02 =
      _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&a[q[0]].x)), _mm_loadu_pd(&a[q[2]].x), 1);
  const __m256d t13 =
      _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&a[q[1]].x)), _mm_loadu_pd(&a[q[3]].x), 1);
  x4 = _mm256_unpacklo_pd(t02, t13);
  y4 = _mm256_unpackhi_pd(t02, t13);
}
#endif

// In every kit: qi(l) is lane l's index (a live index, or a wall entry) and
// hq(l) its ContactHistory.
struct Kit1 {
  static constexpr std::uint32_t W = 1;
  using D = double;
  using Mask = bool;
  static void load_idx(std::uint32_t* out, const std::uint32_t* in) { out[0] = in[0]; }
  static D load(const double* a) { return a[0]; }
  static D get(const double* a, const std::uint32_t* q) { return a[q[0]]; }
  static void load_xy(const Vec* a, const std::uint32_t* q, D& x, D& y) {
    x = a[q[0]].x;
    y = a[q[0]].y;
  }
  template <class Hq>
  static Mask flag(const Hq& hq, std::uint32_t flag) {
    return (hq(0).flags & flag) == flag;
  }
  /// !(d2 >= c2), NaN included: the rows way's test of reach.
  static Mask in_reach(D d2, D c2) { return !(d2 >= c2); }
  static int bits(Mask m) { return m ? 1 : 0; }
  static D max(D a, D b) { return std::max(a, b); }
  static double hmax(D a) { return a; }
  static void store(double* out, D a) { out[0] = a; }
  /// Lane qi(l)'s two records (fx, fy, t, overlap) at cf[2 qi + 1] (its
  /// owner's) and cf[2 qi + 2] (its partner's: the force negated, times -1
  /// is exact; the torque factor as it is).
  template <class Q>
  static void records(ChunkEntry* cf, const Q& qi, D fx, D fy, D t, D ov) {
    cf[2 * qi(0) + 1] = ChunkEntry{fx, fy, t, ov};
    cf[2 * qi(0) + 2] = ChunkEntry{-1.0 * fx, -1.0 * fy, t, ov};
  }
  /// The lanes' records one after another from at (a wall entry's one).
  static void rows(ChunkEntry* at, D fx, D fy, D t, D ov) { at[0] = ChunkEntry{fx, fy, t, ov}; }
  /// k at out, and 1 if hit (else 0, and k is written over next).
  static std::uint32_t append(std::uint32_t* out, std::uint32_t k, int hit) {
    out[0] = k;
    return hit != 0 ? 1 : 0;
  }
};

#if defined(__AVX2__)
struct Kit4 {
  static constexpr std::uint32_t W = 4;
  using D = lanes::Lanes4;
  using Mask = lanes::Mask4;
  [[gnu::always_inline]] static void load_idx(std::uint32_t* out, const std::uint32_t* in) {
    _mm_store_si128(reinterpret_cast<__m128i*>(out), _mm_loadu_si128(reinterpret_cast<const __m128i*>(in)));
  }
  [[gnu::always_inline]] static D load(const double* a) { return {_mm256_loadu_pd(a)}; }
  [[gnu::always_inline]] static D get(const double* a, const std::uint32_t* q) {
    return {_mm256_setr_pd(a[q[0]], a[q[1]], a[q[2]], a[q[3]])};
  }
  [[gnu::always_inline]] static void load_xy(const Vec* a, const std::uint32_t* q, D& x, D& y) {
    load_xy4(a, q, x.v, y.v);
  }
  template <class Hq>
  [[gnu::always_inline]] static Mask flag(const Hq& hq, std::uint32_t flag) {
    const __m128i f4 = _mm_setr_epi32(static_cast<int>(hq(0).flags), static_cast<int>(hq(1).flags),
                                      static_cast<int>(hq(2).flags), static_cast<int>(hq(3).flags));
    const __m128i b4 = _mm_cmpeq_epi32(_mm_and_si128(f4, _mm_set1_epi32(static_cast<int>(flag))),
                                       _mm_set1_epi32(static_cast<int>(flag)));
    return {_mm256_castsi256_pd(_mm256_cvtepi32_epi64(b4))};
  }
  [[gnu::always_inline]] static Mask in_reach(D d2, D c2) { return {_mm256_cmp_pd(d2.v, c2.v, _CMP_NGE_UQ)}; }
  [[gnu::always_inline]] static int bits(Mask m) { return _mm256_movemask_pd(m.m); }
  [[gnu::always_inline]] static D max(D a, D b) { return {_mm256_max_pd(a.v, b.v)}; }
  [[gnu::always_inline]] static double hmax(D a) {
    alignas(32) double m[4];
    _mm256_store_pd(m, a.v);
    return std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
  }
  [[gnu::always_inline]] static void store(double* out, D a) { _mm256_store_pd(out, a.v); }
  /// Four lane vectors (fx, fy, t, overlap) as four records: a 4 x 4 transpose.
  [[gnu::always_inline]] static void transpose(__m256d fx, __m256d fy, __m256d t, __m256d ov, __m256d (&r)[4]) {
    const __m256d xy02 = _mm256_unpacklo_pd(fx, fy), xy13 = _mm256_unpackhi_pd(fx, fy);
    const __m256d to02 = _mm256_unpacklo_pd(t, ov), to13 = _mm256_unpackhi_pd(t, ov);
    r[0] = _mm256_permute2f128_pd(xy02, to02, 0x20);
    r[1] = _mm256_permute2f128_pd(xy13, to13, 0x20);
    r[2] = _mm256_permute2f128_pd(xy02, to02, 0x31);
    r[3] = _mm256_permute2f128_pd(xy13, to13, 0x31);
  }
  template <class Q>
  [[gnu::always_inline]] static void records(ChunkEntry* cf, const Q& qi, __m256d fx, __m256d fy, __m256d t,
                                             __m256d ov) {
    __m256d r[4];
    transpose(fx, fy, t, ov, r);
    const __m256d flip = _mm256_setr_pd(-1.0, -1.0, 1.0, 1.0);
    for (std::uint32_t l = 0; l < 4; ++l) {
      ChunkEntry* const ce = cf + 2 * qi(l) + 1;
      _mm256_store_pd(&ce[0].fx, r[l]);
      _mm256_store_pd(&ce[1].fx, _mm256_mul_pd(r[l], flip));
    }
  }
  template <class Q>
  [[gnu::always_inline]] static void records(ChunkEntry* cf, const Q& qi, D fx, D fy, D t, D ov) {
    records(cf, qi, fx.v, fy.v, t.v, ov.v);
  }
  [[gnu::always_inline]] static void rows(ChunkEntry* at, __m256d fx, __m256d fy, __m256d t, __m256d ov) {
    __m256d r[4];
    transpose(fx, fy, t, ov, r);
    for (std::uint32_t l = 0; l < 4; ++l) _mm256_store_pd(&at[l].fx, r[l]);
  }
  [[gnu::always_inline]] static void rows(ChunkEntry* at, D fx, D fy, D t, D ov) { rows(at, fx.v, fy.v, t.v, ov.v); }
  /// The indices k + l of the lanes l set in hit, in order, at out (W are
  /// written); returns how many.
  [[gnu::always_inline]] static std::uint32_t append(std::uint32_t* out, std::uint32_t k, int hit) {
    return append_hits(out, k, hit);
  }
};

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
struct Kit8 {
  static constexpr std::uint32_t W = 8;
  using D = lanes::Lanes8;
  using Mask = lanes::Mask8;
  [[gnu::always_inline]] static void load_idx(std::uint32_t* out, const std::uint32_t* in) {
    _mm256_store_si256(reinterpret_cast<__m256i*>(out), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(in)));
  }
  [[gnu::always_inline]] static D load(const double* a) { return {_mm512_loadu_pd(a)}; }
  [[gnu::always_inline]] static D get(const double* a, const std::uint32_t* q) {
    return {_mm512_setr_pd(a[q[0]], a[q[1]], a[q[2]], a[q[3]], a[q[4]], a[q[5]], a[q[6]], a[q[7]])};
  }
  [[gnu::always_inline]] static __m512d join(__m256d lo, __m256d hi) {
    return _mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1);
  }
  [[gnu::always_inline]] static __m256d low(__m512d a) { return _mm512_castpd512_pd256(a); }
  [[gnu::always_inline]] static __m256d high(__m512d a) { return _mm512_extractf64x4_pd(a, 1); }
  [[gnu::always_inline]] static void load_xy(const Vec* a, const std::uint32_t* q, D& x, D& y) {
    __m256d x0, y0, x1, y1;
    load_xy4(a, q, x0, y0);
    load_xy4(a, q + 4, x1, y1);
    x.v = join(x0, x1);
    y.v = join(y0, y1);
  }
  template <class Hq>
  [[gnu::always_inline]] static Mask flag(const Hq& hq, std::uint32_t flag) {
    const __m256i f8 = _mm256_setr_epi32(static_cast<int>(hq(0).flags), static_cast<int>(hq(1).flags),
                                         static_cast<int>(hq(2).flags), static_cast<int>(hq(3).flags),
                                         static_cast<int>(hq(4).flags), static_cast<int>(hq(5).flags),
                                         static_cast<int>(hq(6).flags), static_cast<int>(hq(7).flags));
    const __m256i f = _mm256_set1_epi32(static_cast<int>(flag));
    return {_mm256_cmpeq_epi32_mask(_mm256_and_si256(f8, f), f)};
  }
  [[gnu::always_inline]] static Mask in_reach(D d2, D c2) { return {_mm512_cmp_pd_mask(d2.v, c2.v, _CMP_NGE_UQ)}; }
  [[gnu::always_inline]] static int bits(Mask m) { return m.m; }
  [[gnu::always_inline]] static D max(D a, D b) { return {_mm512_max_pd(a.v, b.v)}; }
  [[gnu::always_inline]] static double hmax(D a) { return std::max(Kit4::hmax({low(a.v)}), Kit4::hmax({high(a.v)})); }
  [[gnu::always_inline]] static void store(double* out, D a) { _mm512_store_pd(out, a.v); }
  template <class Q>
  [[gnu::always_inline]] static void records(ChunkEntry* cf, const Q& qi, D fx, D fy, D t, D ov) {
    Kit4::records(cf, qi, low(fx.v), low(fy.v), low(t.v), low(ov.v));
    Kit4::records(cf, [&qi](std::uint32_t l) { return qi(l + 4); }, high(fx.v), high(fy.v), high(t.v), high(ov.v));
  }
  [[gnu::always_inline]] static void rows(ChunkEntry* at, D fx, D fy, D t, D ov) {
    Kit4::rows(at, low(fx.v), low(fy.v), low(t.v), low(ov.v));
    Kit4::rows(at + 4, high(fx.v), high(fy.v), high(t.v), high(ov.v));
  }
  [[gnu::always_inline]] static std::uint32_t append(std::uint32_t* out, std::uint32_t k, int hit) {
    const __m256i idx =
        _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), _mm256_maskz_compress_epi32(static_cast<__mmask8>(hit), idx));
    return static_cast<std::uint32_t>(__builtin_popcount(static_cast<unsigned>(hit)));
  }
};
#endif

/// Two groups of a kit's lanes at once (lanes::Twice): lane l < Kit::W is
/// the first group's, the others the second's.
template <class Kit>
struct KitTwice {
  static constexpr std::uint32_t H = Kit::W, W = 2 * H;
  using D = lanes::Twice<typename Kit::D>;
  using Mask = lanes::Twice<typename Kit::Mask>;
  template <class F>
  [[gnu::always_inline]] static auto second(const F& f) {
    return [&f](std::uint32_t l) -> decltype(auto) { return f(l + H); };
  }
  [[gnu::always_inline]] static void load_idx(std::uint32_t* out, const std::uint32_t* in) {
    Kit::load_idx(out, in);
    Kit::load_idx(out + H, in + H);
  }
  [[gnu::always_inline]] static D load(const double* a) { return {Kit::load(a), Kit::load(a + H)}; }
  [[gnu::always_inline]] static D get(const double* a, const std::uint32_t* q) {
    return {Kit::get(a, q), Kit::get(a, q + H)};
  }
  [[gnu::always_inline]] static void load_xy(const Vec* a, const std::uint32_t* q, D& x, D& y) {
    Kit::load_xy(a, q, x.a, y.a);
    Kit::load_xy(a, q + H, x.b, y.b);
  }
  template <class Hq>
  [[gnu::always_inline]] static Mask flag(const Hq& hq, std::uint32_t flag) {
    return {Kit::flag(hq, flag), Kit::flag(second(hq), flag)};
  }
  [[gnu::always_inline]] static Mask in_reach(D d2, D c2) {
    return {Kit::in_reach(d2.a, c2.a), Kit::in_reach(d2.b, c2.b)};
  }
  [[gnu::always_inline]] static int bits(Mask m) { return Kit::bits(m.a) | Kit::bits(m.b) << H; }
  [[gnu::always_inline]] static D max(D a, D b) { return {Kit::max(a.a, b.a), Kit::max(a.b, b.b)}; }
  [[gnu::always_inline]] static double hmax(D a) { return std::max(Kit::hmax(a.a), Kit::hmax(a.b)); }
  [[gnu::always_inline]] static void store(double* out, D a) {
    Kit::store(out, a.a);
    Kit::store(out + H, a.b);
  }
  template <class Q>
  [[gnu::always_inline]] static void records(ChunkEntry* cf, const Q& qi, D fx, D fy, D t, D ov) {
    Kit::records(cf, qi, fx.a, fy.a, t.a, ov.a);
    Kit::records(cf, second(qi), fx.b, fy.b, t.b, ov.b);
  }
  [[gnu::always_inline]] static void rows(ChunkEntry* at, D fx, D fy, D t, D ov) {
    Kit::rows(at, fx.a, fy.a, t.a, ov.a);
    Kit::rows(at + H, fx.b, fy.b, t.b, ov.b);
  }
  [[gnu::always_inline]] static std::uint32_t append(std::uint32_t* out, std::uint32_t k, int hit) {
    const std::uint32_t n = Kit::append(out, k, hit & ((1 << H) - 1));
    return n + Kit::append(out + n, k + H, hit >> H);
  }
};
#endif

/// Runs body(Kit{}) for each kit from the widest this build has down to
/// one lane: body advances its cursor while a whole group of Kit::W is
/// left, so that the narrower kits take what remains.
template <class Body>
[[gnu::always_inline]] inline void widest_first(const Body& body) {
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
  body(KitTwice<Kit8>{});
  body(Kit8{});
#endif
#if defined(__AVX2__)
  body(Kit4{});
#endif
  body(Kit1{});
}

}  // namespace wetsilo::force_detail

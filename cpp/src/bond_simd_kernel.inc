// The intact-bond update of bond_forces.cpp, W bonds per instruction. Included by
// bond_simd_{sse2,avx2,avx512}.cpp, which define SNOWDEM_SIMD_W, SNOWDEM_SIMD_NAME,
// SNOWDEM_SIMD_SQRT(v) and SNOWDEM_SIMD_ANY(m) (non-zero if any lane's sign bit is set).
//
// Every line repeats the scalar kernel's arithmetic in the scalar kernel's order (Eigen's 3-vector
// dot, norm and cross products evaluate left to right), so the lanes round exactly like the
// scalar code: change one and change the other. Branches of the scalar code become selects;
// the rare work (fracture bookkeeping, exp of a strongly compressed neck) is left to the
// caller or done lane by lane.
//
// Everything here has internal linkage: this file is compiled with AVX flags, and no function
// of it may be shared with (and picked by the linker for) the portable code.
#include <cmath>
#include <cstdint>

#include "snowdem/bond_simd.hpp"
#include "snowdem/units.hpp"
#include "snowdem/vector_shuffle.hpp"

namespace snowdem {
namespace simd {
namespace {

constexpr int W = SNOWDEM_SIMD_W;
// Form each block's head one block ahead (Head below): faster with 8 lanes, slower with 4 (their
// blocks are short, so the processor presumably overlaps them by itself; measured in-process,
// session 16). SNOWDEM_SIMD_HEAD_AHEAD forces it (bond_simd_sse2_ahead.cpp, for the tests).
#ifdef SNOWDEM_SIMD_HEAD_AHEAD
constexpr bool kHeadAhead = true;
#else
constexpr bool kHeadAhead = W >= 8;
#endif
typedef double V __attribute__((vector_size(8 * W)));
typedef long long Mask __attribute__((vector_size(8 * W)));  // lane masks: -1 true, 0 false

struct V3 {
  V x, y, z;
};

inline V splat(double s) {
  V v = {};
  for (int l = 0; l < W; ++l) v[l] = s;
  return v;
}
inline V vsqrt(V v) { return SNOWDEM_SIMD_SQRT(v); }
inline V sel(Mask m, V a, V b) { return m ? a : b; }
inline Mask msplat(long long s) {
  Mask m = {};
  for (int l = 0; l < W; ++l) m[l] = s;
  return m;
}
inline V vabs(V v) { return (V)((Mask)v & ~(Mask)splat(-0.0)); }  // clears the sign bit, like fabs
inline V3 sel3(Mask m, const V3& a, const V3& b) { return {sel(m, a.x, b.x), sel(m, a.y, b.y), sel(m, a.z, b.z)}; }
inline V dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V sqnorm(const V3& a) { return a.x * a.x + a.y * a.y + a.z * a.z; }
inline V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline V3 add(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 sub(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 mul(const V3& a, V s) { return {a.x * s, a.y * s, a.z * s}; }
inline V3 mul(V s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline V3 mul(double s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }

inline V gather(const double* base, const long long* off) {
  V v = {};
  for (int l = 0; l < W; ++l) v[l] = base[off[l]];
  return v;
}
// (through one pointer a lane: with base[off + 1] and base[off + 2] GCC formed and spilled each
// field's byte offset; the bonded step x1.01-1.03 at 5,000 grains, x1.00-1.01 at 20,000, AVX2,
// in-process, session 24: little, but the same bits and simpler)
inline V3 gather3(const double* base, const long long* off) {
  V3 r = {};
  for (int l = 0; l < W; ++l) {
    const double* row = base + off[l];
    r.x[l] = row[0];
    r.y[l] = row[1];
    r.z[l] = row[2];
  }
  return r;
}
inline void scatter(double* base, const long long* off, V v, Mask live) {
  for (int l = 0; l < W; ++l)
    if (live[l]) base[off[l]] = v[l];
}
inline void scatter3(double* base, const long long* off, const V3& v, Mask live) {
  for (int l = 0; l < W; ++l) {
    if (!live[l]) continue;
    base[off[l]] = v.x[l];
    base[off[l] + 1] = v.y[l];
    base[off[l] + 2] = v.z[l];
  }
}

// The W vectors' lanes x0 y0 z0 x1 y1 z1 ... stored as 3 W consecutive doubles (the (nb, 3)
// rows of W consecutive bonds): each of the three output vectors is two two-input shuffles,
// x with y, then z, instead of 3 W lane-by-lane stores.
// (Lane indices past W pick from the second input; the 0s fill lanes the next shuffle replaces.)
#define SNOWDEM_ROW3(o, XY, XYZ) \
  const V o = SNOWDEM_SHUFFLE(Mask, SNOWDEM_SHUFFLE(Mask, v.x, v.y, SNOWDEM_UNPAREN XY), v.z, SNOWDEM_UNPAREN XYZ)
#define SNOWDEM_UNPAREN(...) __VA_ARGS__
inline void store_rows3(double* dst, const V3& v) {
#if SNOWDEM_SIMD_W == 2
  SNOWDEM_ROW3(o0, (0, 2), (0, 1));
  SNOWDEM_ROW3(o1, (0, 1), (2, 1));
  SNOWDEM_ROW3(o2, (3, 0), (0, 3));
#elif SNOWDEM_SIMD_W == 4
  SNOWDEM_ROW3(o0, (0, 4, 0, 1), (0, 1, 4, 3));
  SNOWDEM_ROW3(o1, (5, 0, 2, 6), (0, 5, 2, 3));
  SNOWDEM_ROW3(o2, (0, 3, 7, 0), (6, 1, 2, 7));
#elif SNOWDEM_SIMD_W == 8
  SNOWDEM_ROW3(o0, (0, 8, 0, 1, 9, 0, 2, 10), (0, 1, 8, 3, 4, 9, 6, 7));
  SNOWDEM_ROW3(o1, (0, 3, 11, 0, 4, 12, 0, 5), (10, 1, 2, 11, 4, 5, 12, 7));
  SNOWDEM_ROW3(o2, (13, 0, 6, 14, 0, 7, 15, 0), (0, 13, 2, 3, 14, 5, 6, 15));
#endif
  __builtin_memcpy(dst, &o0, sizeof(V));
  __builtin_memcpy(dst + W, &o1, sizeof(V));
  __builtin_memcpy(dst + 2 * W, &o2, sizeof(V));
}
#undef SNOWDEM_ROW3
#undef SNOWDEM_UNPAREN

// gather3's three fields from rows of 4 doubles (x, y, z and the next grain's x, unused) moved
// into lanes by shuffles: 8 loads, 4 inserts and 7 shuffles in place of 24 single loads and the
// inserts that build three vectors of them (the grains' loads, 6 such triples per block, were the
// largest share of the kernel's instructions).
// Every row must have a fourth double after it: the caller takes gather3 where a lane is the
// last grain. AVX-512 only: with AVX2 the same rows through a 4 x 4 transpose made the whole step
// 1.5x slower (measured in-process, Intel, GCC's generic shuffles); by 4 loads, unpacks and
// two-lane permutes (intrinsics) it was x0.99-1.00 on Zen 3 (session 22): not worth a variant.
#if SNOWDEM_SIMD_W == 8
#define SNOWDEM_SIMD_ROWS 1
typedef double Row4 __attribute__((vector_size(32), aligned(8)));  // unaligned rows
inline V3 gather3_rows(const double* base, const long long* off) {
  // r[k] = the rows of lanes k and k + 4 (each x y z .); then x and z, y and . of two lanes side
  // by side; then whole fields
  V r[4];
  for (int k = 0; k < 4; ++k) {
#if SNOWDEM_HAS_SHUFFLEVECTOR  // two rows joined into one vector
    Row4 lo, hi;
    __builtin_memcpy(&lo, base + off[k], sizeof(Row4));
    __builtin_memcpy(&hi, base + off[k + 4], sizeof(Row4));
    r[k] = __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7);
#else  // (GCC before 12 cannot widen by a shuffle)
    __builtin_memcpy(reinterpret_cast<double*>(&r[k]), base + off[k], sizeof(Row4));
    __builtin_memcpy(reinterpret_cast<double*>(&r[k]) + 4, base + off[k + 4], sizeof(Row4));
#endif
  }
#define SNOWDEM_EVEN 0, 8, 2, 10, 4, 12, 6, 14
#define SNOWDEM_ODD 1, 9, 3, 11, 5, 13, 7, 15
#define SNOWDEM_FIRST 0, 1, 8, 9, 4, 5, 12, 13
#define SNOWDEM_SECOND 2, 3, 10, 11, 6, 7, 14, 15
  const V xz01 = SNOWDEM_SHUFFLE(Mask, r[0], r[1], SNOWDEM_EVEN), y01 = SNOWDEM_SHUFFLE(Mask, r[0], r[1], SNOWDEM_ODD);
  const V xz23 = SNOWDEM_SHUFFLE(Mask, r[2], r[3], SNOWDEM_EVEN), y23 = SNOWDEM_SHUFFLE(Mask, r[2], r[3], SNOWDEM_ODD);
  return {SNOWDEM_SHUFFLE(Mask, xz01, xz23, SNOWDEM_FIRST), SNOWDEM_SHUFFLE(Mask, y01, y23, SNOWDEM_FIRST),
          SNOWDEM_SHUFFLE(Mask, xz01, xz23, SNOWDEM_SECOND)};
#undef SNOWDEM_EVEN
#undef SNOWDEM_ODD
#undef SNOWDEM_FIRST
#undef SNOWDEM_SECOND
}
#endif

// The bond fields a block loads: the mechanical state, then strength factor and lever (BondTile).
constexpr int kFields = kBondStateDoubles + 2;
constexpr std::size_t kPrefetchBlocks = 4;
constexpr std::size_t kPrefetchTiles = kPrefetchBlocks * W / kBondTile > 0 ? kPrefetchBlocks * W / kBondTile : 1;
// The prefetched tile's lines in four groups, issued at four points of a block (before its
// head, its creep, its stresses and its stores) instead of all at its start: a burst of 17
// prefetches fills the core's line fill buffers (10-12) and the kernel stalls on the burst's
// tail (perf put 12 % of the block's samples on the prefetch loop). Spread out: x1.04-1.08 at
// 20,000 grains, x1.01-1.04 at 5,000, 1 thread, in-process against nulls of x0.99-1.01
// (benchmarks/README.md session 20).
constexpr std::size_t kTileLines = sizeof(BondTile) / 64;
static_assert(sizeof(BondTile) % 64 == 0, "a tile is whole cache lines");
constexpr int kPrefetchGroups = 4;
constexpr std::size_t prefetch_group_end(int g) { return (kTileLines * g + kPrefetchGroups - 1) / kPrefetchGroups; }
inline void prefetch_group(const char* tile, int g) {
  if (!tile) return;
  for (std::size_t line = prefetch_group_end(g); line < prefetch_group_end(g + 1); ++line)
    __builtin_prefetch(tile + 64 * line);
}
static_assert(kBondTile % W == 0, "a block of W consecutive bonds from a multiple of W lies in one tile");

// Where field c of bond k is: tile_offset(k) + c * kBondTile doubles after field 0 of tile 0.
inline long long tile_offset(std::size_t k) {
  return static_cast<long long>(k / kBondTile) * kTileDoubles + static_cast<long long>(k % kBondTile);
}
// A block's fields [first, first + count) as one vector each: W consecutive bonds (a block from a
// multiple of W, so within one tile) by one load per field, a short block lane by lane.
inline void load_state(const double* base, const long long* kd, bool full, V* f, int first, int count) {
  // unrolled, the test of full outside: as a loop the fields went through the stack
  if (full) {
#pragma GCC unroll 16
    for (int c = first; c < first + count; ++c) __builtin_memcpy(&f[c], base + kd[0] + c * kBondTile, sizeof(V));
  } else {
#pragma GCC unroll 16
    for (int c = first; c < first + count; ++c) f[c] = gather(base + c * kBondTile, kd);
  }
}
// ... and back (a short block: the intact lanes only)
inline void store_state(double* base, const long long* kd, bool full, Mask live, const V* f, int first,
                        int count) {
  if (full) {
#pragma GCC unroll 16
    for (int c = first; c < first + count; ++c) __builtin_memcpy(base + kd[0] + c * kBondTile, &f[c], sizeof(V));
  } else {
#pragma GCC unroll 16
    for (int c = first; c < first + count; ++c) scatter(base + c * kBondTile, kd, f[c], live);
  }
}

// A block's state fields as the kernel reads them: a whole block's (W consecutive bonds of one
// tile) in place, each field one vector load from one base pointer, so that the loads fold into
// the arithmetic that uses them; any other block's gathered lane by lane into a copy. In place,
// a field must be read before the block stores its own (block_rest reads them before its
// stores). (With 4 lanes, in place of a copy of every block's fields into its head: 3 % fewer
// instructions a block, x1.02-1.04 of the whole bonded step, bit-identical, measured in-process
// on Zen 3, session 23. A head formed ahead, with 8 lanes, needs the copy: the next block's
// fields are loaded a block early.)
struct TileFields {
  const double* p;  // field 0 of the block's first bond
  V operator[](int c) const {
    V v;
    __builtin_memcpy(&v, p + c * kBondTile, sizeof(V));
    return v;
  }
};
struct CopiedFields {
  V g[kFields];
  V operator[](int c) const { return g[c]; }
};
inline void fill_fields(const double* base, const long long* kd, bool, TileFields& f) { f.p = base + kd[0]; }
inline void fill_fields(const double* base, const long long* kd, bool whole, CopiedFields& f) {
  load_state(base, kd, whole, f.g, 0, kFields);
}

// any lane set: the sign bits in one instruction (a loop over the lanes tested them one by one)
inline bool any(Mask m) { return SNOWDEM_SIMD_ANY(m) != 0; }

// bond_area of bond.hpp; the other section factors are formed from it as the scalar kernel forms
// them (J / r_b^2 = A / 2, I / r_b^2 = A / 4, J / r_b = A r_b / 2, I / r_b = A r_b / 4).
inline V area(V r) { return kPi * r * r; }

// relax_cubic of bond.hpp (k = 2 M^3 C dt, s2 = e_tr^2): the series where it is exact, the
// division and square root only when an intact lane needs them; x_max gathers the largest x lane
// by lane. A zero strain needs no select: x = 0 gives the ratio 1 and q and released +0.0, the
// scalar values.
inline V relax_cubic(V k, V s2, Mask live, V& q, V& released, V& x_max) {
  const V x = k * s2;
  x_max = sel(x > x_max, x, x_max);
  const Mask series = x < kRelaxSeriesLimit;
  q = x * (0.5 - x * (0.375 - x * (0.3125 - x * 0.2734375)));
  V r = 1.0 - q;
  if (any(~series & live)) {
    const V r_root = 1.0 / vsqrt(1.0 + x);
    r = sel(series, r, r_root);
    q = sel(series, q, 1.0 - r_root);
  }
  released = s2 * (q * (2.0 - q));
  return r;
}

// rotate_strains_into_plane of bond.hpp: the series in every lane, rotate_into_plane's division
// and root only in the intact lanes that need them (a broken lane's strains are not rotated
// between steps, so its y grows; its result is not stored)
inline void restore_lane(V3& r, const V3& u, V len2, int l) {
  const double new2 = u.x[l] * u.x[l] + u.y[l] * u.y[l] + u.z[l] * u.z[l];
  if (!(new2 > 0.0)) {
    r.x[l] = u.x[l]; r.y[l] = u.y[l]; r.z[l] = u.z[l];
    return;
  }
  const double f = std::sqrt(len2[l] / new2);
  r.x[l] = u.x[l] * f; r.y[l] = u.y[l] * f; r.z[l] = u.z[l] * f;
}
inline void rotate_strains_into_plane(V3& s, V3& b, const V3& n, Mask live) {
  const V ls2 = sqnorm(s), lb2 = sqnorm(b);
  const V ds = dot(n, s), db = dot(n, b);
  const V3 us = sub(s, mul(n, ds)), ub = sub(b, mul(n, db));
  const V one = splat(1.0);
  const V ps = sel(ls2 == 0.0, one, ls2), pb = sel(lb2 == 0.0, one, lb2);
  const V q = 1.0 / (ps * pb);
  const V ys = ds * ds * (pb * q), yb = db * db * (ps * q);
  V3 rs = mul(us, 1.0 + ys * (0.5 + 0.375 * ys)), rb = mul(ub, 1.0 + yb * (0.5 + 0.375 * yb));
  const Mask slow_s = ~(ys < kPlaneSeriesLimit), slow_b = ~(yb < kPlaneSeriesLimit);
  if (any((slow_s | slow_b) & live))
    for (int l = 0; l < W; ++l) {
      if (!live[l]) continue;
      if (slow_s[l]) restore_lane(rs, us, ls2, l);
      if (slow_b[l]) restore_lane(rb, ub, lb2, l);
    }
  s = sel3(ls2 == 0.0, s, rs);
  b = sel3(lb2 == 0.0, b, rb);
}

// The lanes' grains' 3-vectors: by rows where every lane's row has a double after it (AVX-512),
// else one by one
inline V3 grain_rows(const double* base, const long long* off, bool rows) {
#ifdef SNOWDEM_SIMD_ROWS
  if (rows) return gather3_rows(base, off);
#else
  (void)rows;
#endif
  return gather3(base, off);
}

// A block's head: its lanes, its grains' velocities, its state, the bond's direction and length,
// its strains turned into the new plane, and the creep factors that need no velocity (pressure
// melting, the neck's height). Formed one block ahead of the rest (the velocities' part of the
// strains, the creep update, the forces, the stores): the grains' rows have a block's time to
// arrive, and the roots and divisions at the head of every block's dependency chain run while the
// block before is worked on (x1.11-1.16 of the whole bonded step with 8 lanes, measured in-process,
// session 16; the positions and divisions alone ahead gave x1.05). With 4 lanes the head is formed
// at the start of its own block (kHeadAhead): ahead it cost x0.93-0.98 there, in place it gave
// x1.03-1.09 over the loads spread through the block. The arithmetic is the one of a single pass,
// in the same order, so the results are the same to the bit.
template <class Fields>
struct Head {
  long long kd[W], kk[W], gi[W], gj[W];
  Mask live;  // intact lanes (-1); broken lanes compute but store nothing
  bool rows, whole;
  Fields f0;  // the state as loaded (its strains 4-6 and 8-10 before the turn that gam_s, gam_b hold)
  V3 n, gam_s, gam_b, vi, vj, wi, wj;
  V li, lj, e_total, eps_n, fpm, h_grow;
};

// A whole block's lanes (W consecutive bonds of one tile): the pairs and intact flags of all
// lanes by one vector load each, in place of the lane-by-lane loop below (about 30 scalar
// instructions a lane). The same values as that loop. (With the offsets and the order of
// form_head below: x1.07-1.12 of the whole bonded step at 20,000 grains, 1 thread, in-process,
// session 19.)
template <class H>
inline void whole_block_lanes(const BondKernelArgs& a, std::size_t b0, H& h) {
  typedef unsigned long long U __attribute__((vector_size(8 * W)));
  const BondTile& tile = a.tiles[b0 / kBondTile];
  const std::size_t lane0 = b0 % kBondTile;
  U pair, intact;  // lane l: grain i in the low 32 bits, j in the high ones; the flag, its padding
  __builtin_memcpy(&pair, &tile.pair[lane0][0], sizeof(U));
  __builtin_memcpy(&intact, &tile.intact[lane0][0], sizeof(U));
  const U low = (U)msplat(0xffffffffLL);
  const Mask gi = (Mask)((pair & low) * 3), gj = (Mask)((pair >> 32) * 3);
  // the grains' offsets by scalar loads: grain_rows reads them one by one at once, and a load
  // of one lane from the vector just stored waits for the store (no forwarding)
  for (int l = 0; l < W; ++l) {
    h.gi[l] = 3LL * tile.pair[lane0 + l][0];
    h.gj[l] = 3LL * tile.pair[lane0 + l][1];
  }
  Mask lane = {};
  for (int l = 0; l < W; ++l) lane[l] = l;
  const Mask kk = msplat(static_cast<long long>(b0)) + lane, kd = msplat(tile_offset(b0)) + lane;
  __builtin_memcpy(h.kk, &kk, sizeof(Mask));
  __builtin_memcpy(h.kd, &kd, sizeof(Mask));
  h.live = (Mask)((intact & low) != 0);
  // a fourth double after every lane's row: no lane's grain is the last one (3 g < 3 (n - 1))
  const Mask g = gi > gj ? gi : gj;
  h.rows = !any(g >= msplat(3 * (static_cast<long long>(a.n_grains) - 1)));
}

// A block's lanes one by one: a block at the ends of a range, with lanes outside it
template <class H>
inline void form_lanes(const BondKernelArgs& a, std::size_t b0, std::size_t begin, std::size_t end, H& h) {
  std::size_t last_grain = 0;
  Mask live = {};
  for (int l = 0; l < W; ++l) {
    // lanes outside [begin, end) repeat the range's first or last bond: they compute the same
    // values from the same inputs (every load comes before every store), so the duplicate
    // writes agree, and they never touch the bonds of another range (another chunk, perhaps
    // another thread's)
    const std::size_t k = b0 + l < begin ? begin : b0 + l < end ? b0 + l : end - 1;
    h.kk[l] = static_cast<long long>(k);
    h.kd[l] = tile_offset(k);
    const BondTile& tile = a.tiles[k / kBondTile];
    const std::size_t lane = k % kBondTile;
    const std::uint32_t i = tile.pair[lane][0], j = tile.pair[lane][1];
    live[l] = tile.intact[lane][0] != 0 ? -1 : 0;
    h.gi[l] = 3LL * i;
    h.gj[l] = 3LL * j;
    // (no std::max: nothing inline from the standard library in these translation units)
    const std::size_t g = i > j ? i : j;
    last_grain = g > last_grain ? g : last_grain;
  }
  h.live = live;
  h.rows = last_grain + 1 < a.n_grains;  // a fourth double after every lane's row (for grain_rows)
}

// The head's arithmetic, from the bond's vector and length and the loaded state, in an order
// that starts each division and root as early as its inputs allow and uses its result as late as
// possible: the processor retires in order, so a result at the end of a long chain (root,
// division, then the pressure-melting division) stalls everything behind it unless the work in
// between covers its latency.
template <class H>
inline void form_head_rest(const BondKernelArgs& a, double inv_T, const V3& dx, V dist, H& h) {
  const auto& f0 = h.f0;
  const V rb = f0[0], L0 = f0[1], cap = f0[2], vp_n = f0[11], inv_L0 = f0[12], lever = f0[kLeverField];
  const bool melting = a.creep_step && a.pressure_melting;
  const V inv_dist = 1.0 / dist;
  h.e_total = (dist - L0) * inv_L0;
  h.eps_n = h.e_total - vp_n;
  // the pressure-melting temperature of a compressed neck: its division started here, its
  // factor formed below
  V sig = {}, inv_Teff = {};
  if (melting) {
    sig = a.E * h.eps_n;
    const double T_max = kIcePointK - 1e-3;
    V Teff = a.temperature + a.melting_slope * (-sig);
    Teff = sel(T_max < Teff, splat(T_max), Teff);
    inv_Teff = 1.0 / Teff;
  }
  h.gam_s = {f0[4], f0[5], f0[6]};
  h.gam_b = {f0[8], f0[9], f0[10]};
  h.n = {dx.x * inv_dist, dx.y * inv_dist, dx.z * inv_dist};
  h.li = dist * lever;
  h.lj = dist - h.li;
  rotate_strains_into_plane(h.gam_s, h.gam_b, h.n, h.live);

  // the pressure-melting factor
  h.fpm = splat(1.0);
  if (melting) {
    const V x = a.q_over_r * (inv_T - inv_Teff);
    const Mask active = sig < 0.0;
    const Mask series = x < 0.02;
    const V f = 1.0 + x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0))));
    h.fpm = sel(active, f, h.fpm);
    const Mask need_exp = active & ~series & h.live;
    if (any(need_exp))
      for (int l = 0; l < W; ++l)
        if (need_exp[l]) h.fpm[l] = std::exp(x[l]);
  }
  // the neck's height for its growth last: its root, from the state alone, would otherwise take
  // the divider before the chain above
  if (a.creep_step && a.growth) {
    V h2 = cap * cap - rb * rb;
    h2 = sel(h2 < 0.0, splat(0.0), h2);
    h.h_grow = vsqrt(h2);
  } else {
    h.h_grow = splat(0.0);  // not read; set so that no path leaves it uninitialised (GCC warned)
  }
}

template <class H>
inline void form_head(const BondKernelArgs& a, double inv_T, std::size_t b0, std::size_t begin, std::size_t end,
                      H& h) {
  h.whole = b0 >= begin && b0 + W <= end;  // W consecutive bonds of the range
  if (h.whole) whole_block_lanes(a, b0, h);
  else form_lanes(a, b0, begin, end, h);
  // the positions first, and the root of the distance at once: the head's longest chain starts
  // there, and the other rows and the state load while it runs
  const V3 pi = grain_rows(a.pos, h.gi, h.rows), pj = grain_rows(a.pos, h.gj, h.rows);
  const V3 dx = sub(pj, pi);
  const V dist = vsqrt(sqnorm(dx));
  h.vi = grain_rows(a.vel, h.gi, h.rows);
  h.vj = grain_rows(a.vel, h.gj, h.rows);
  h.wi = grain_rows(a.angvel, h.gi, h.rows);
  h.wj = grain_rows(a.angvel, h.gj, h.rows);
  double* const state = &a.tiles[0].field[0][0];
  fill_fields(state, h.kd, h.whole, h.f0);
  form_head_rest(a, inv_T, dx, dist, h);
}

static_assert(kCreepLanes % W == 0, "the creep partial sums split into whole vectors");
constexpr int kCreepVectors = kCreepLanes / W;

// Everything of a block after its head: the strains' velocity part, creep, stresses, forces,
// fracture test, stores. Inlined by force where the head is formed ahead (as the single loop
// body was before).
#if defined(SNOWDEM_SIMD_HEAD_AHEAD) || SNOWDEM_SIMD_W >= 8
#define SNOWDEM_BLOCK_INLINE __attribute__((always_inline)) inline
#else
#define SNOWDEM_BLOCK_INLINE inline
#endif
template <class H>
SNOWDEM_BLOCK_INLINE void block_rest(const BondKernelArgs& a, const H& hd, std::size_t b0, std::size_t begin,
                                     std::size_t end, const char* ahead, V* creep_sums, V& x_max) {
  const double dt = a.dt, E = a.E, G = a.G;
  double* const state = &a.tiles[0].field[0][0];
  const long long* kd = hd.kd;
  const long long* kk = hd.kk;
  const Mask live = hd.live;
  const bool whole = hd.whole;
  const V3 vi = hd.vi, vj = hd.vj, wi = hd.wi, wj = hd.wj;
  const auto& f0 = hd.f0;
  V rb = f0[0];
  const V L0 = f0[1], cap = f0[2];
  V3 gam_s = hd.gam_s;
  V gam_t = f0[7];
  V3 gam_b = hd.gam_b;
  V vp_n = f0[11];
  const V inv_L0 = f0[12];
  const V sf = f0[kStrengthField];

  // ---- kinematics (the rest of them)
  const V3 n = hd.n;
  const V li = hd.li, lj = hd.lj;
  // (v_j - w_j x l_j n) - (v_i + w_i x l_i n) as (v_j - v_i) - (l_j w_j + l_i w_i) x n: 12
  // multiplies in place of 18 (the scalar kernel likewise)
  const V3 vrel = sub(sub(vj, vi), cross(add(mul(lj, wj), mul(li, wi)), n));
  const V3 vt = sub(vrel, mul(dot(vrel, n), n));
  const V dt_L = dt * inv_L0;
  gam_s = add(gam_s, mul(vt, dt_L));
  const V3 wrel = sub(wj, wi);
  const V wn = dot(wrel, n);
  const V peripheral = dt_L * rb;
  gam_t = gam_t + wn * peripheral;
  gam_b = add(gam_b, mul(sub(wrel, mul(wn, n)), peripheral));
  const V e_total = hd.e_total;
  V eps_n = hd.eps_n;

  prefetch_group(ahead, 1);
  // ---- creep (eq. 12), with the pressure-melting factor of a compressed neck; with multi-rate
  // creep not in the steps between creep updates
  V w = splat(0.0);  // creep work
  V x_block = {};    // largest creep step of the block's lanes (broken lanes' are dropped below)
  if (a.creep_step) {
    const V A = area(rb);
    const V fpm = hd.fpm;
    const V ku = a.k_uniaxial * fpm, ks = a.k_shear * fpm;
    const V e_tr = eps_n;
    V q, released;
    relax_cubic(ku, e_tr * e_tr, live, q, released, x_block);
    const V dvp = e_tr * q;
    vp_n = vp_n + dvp;
    eps_n = e_total - vp_n;
    // the work 0.5 M released x section x L0 of the four modes (sections A, A, J / r^2 = A / 2,
    // I / r^2 = A / 4), with the section and length factored out: 6 multiplies in place of 14
    // (the scalar kernel likewise)
    V w_AL = (0.5 * E) * released;
    gam_s = mul(gam_s, relax_cubic(ks, sqnorm(gam_s), live, q, released, x_block));
    w_AL = w_AL + (0.5 * G) * released;
    gam_t = gam_t * relax_cubic(ks, gam_t * gam_t, live, q, released, x_block);
    w_AL = w_AL + (0.25 * G) * released;
    gam_b = mul(gam_b, relax_cubic(ku, sqnorm(gam_b), live, q, released, x_block));
    w_AL = w_AL + (0.125 * E) * released;
    w = w_AL * (A * L0);
    if (a.growth) {  // neck growth by pressure sintering (eq. 16)
      const V R = cap;
      const V rcap = a.max_radius_ratio * R;
      const Mask grow = (dvp < 0.0) & (rb < rcap);
      if (any(grow & live)) {  // grown_neck_radius of bond.hpp: the series, the rest lane by lane
        const V h = hd.h_grow;
        const V d = dvp * L0 * a.growth_factor;
        const V h_new = h + d;
        const V z = -d * (h + h_new) / (rb * rb);
        const V g = z * (0.5 - z * (0.125 - z * 0.0625));
        V f = 1.0 + g;
        V rnew = rb + rb * g;
        const Mask series = (h_new > 0.0) & (z < kGrowthSeriesLimit) & ~(rnew > rcap);
        const Mask slow = grow & ~series & live;
        if (any(slow))
          for (int l = 0; l < W; ++l) {
            if (!slow[l]) continue;
            if (!(h_new[l] > 0.0 && z[l] < kGrowthSeriesLimit)) {
              rnew[l] = h_new[l] > 0.0 ? rb[l] * std::sqrt(1.0 + z[l]) : R[l];
              f[l] = rnew[l] / rb[l];
            }
            if (rnew[l] > rcap[l]) {
              rnew[l] = rcap[l];
              f[l] = rcap[l] / rb[l];
            }
          }
        gam_t = sel(grow, gam_t * f, gam_t);
        gam_b = sel3(grow, mul(gam_b, f), gam_b);
        rb = sel(grow, rnew, rb);
      }
    }
  }

  prefetch_group(ahead, 2);
  // ---- stresses (eq. 13, corrected), forces and moments (eqs. 14-15)
  const V A2 = area(rb);
  const V sn = E * eps_n;
  const V3 ts = mul(G, gam_s);
  // F = A (sn n + ts); the moments (G gam_t) J / r n + (E gam_b) I / r with J / r = A r / 2,
  // I / r = A r / 4, the moduli folded into the section factors (the scalar kernel likewise)
  const V3 F = mul(add(mul(sn, n), ts), A2);
  const V A2r = A2 * rb;
  const V3 Mo = add(mul(gam_t * ((0.5 * G) * A2r), n), mul(gam_b, (0.25 * E) * A2r));
  const V3 nxF = cross(n, F);
  const V3 Ti = add(mul(li, nxF), Mo), Tj = sub(mul(lj, nxF), Mo);

  // ---- fracture test (failure_mode of bond_forces.cpp); the caller books a broken bond
  Mask mode = msplat(0);
  if (a.fracture) {
    V smax = sn, smin = sn, tau2 = sqnorm(ts);
    if (!a.nominal_fracture) {
      const V3 sb = mul(E, gam_b);
      const V tt = G * gam_t;
      const V sbn = vsqrt(sqnorm(sb)), tau = vsqrt(tau2) + vabs(tt);
      smax = sn + sbn;
      smin = sn - sbn;
      tau2 = tau * tau;
    }
    const V c = a.tensile_strength * sf, d = a.compressive_strength * sf;
    const Mask tension = tau2 >= c * (c - smax);
    const Mask compression = tau2 >= d * (d + smin);
    const Mask normal = (smax >= 0.0) & (smax * smax >= tau2);
    mode = tension ? (normal ? msplat(1) : msplat(2)) : (compression ? msplat(3) : msplat(0));
  }

  prefetch_group(ahead, 3);
  // ---- stores (the intact lanes' results)
  {
    V f1[kBondStateDoubles] = {rb, L0, cap, eps_n, gam_s.x, gam_s.y, gam_s.z, gam_t,
                               gam_b.x, gam_b.y, gam_b.z, vp_n, inv_L0};
    // Only what changes goes back: the strains (fields 3-10: eps_n, gam_s, gam_t, gam_b) every
    // step, the neck radius (0) and the viscoplastic normal strain (11) in creep updates; length,
    // cap radius and 1 / length never. A whole block stores whole vectors, its broken lanes
    // with their state as loaded (so nothing of theirs changes), in place of lane-by-lane
    // stores in every block with a broken bond (with the slow paths asked for the intact lanes
    // only, above: x1.45 of a step with 28 % of the bonds broken, session 20).
    if (whole && any(~live))
      for (int c = 0; c < kBondStateDoubles; ++c) f1[c] = sel(live, f1[c], f0[c]);
    if (a.creep_step) store_state(state, kd, whole, live, f1, 0, 1);
    store_state(state, kd, whole, live, f1, 3, a.creep_step ? 9 : 8);
  }
  if (whole) {  // whole rows; a lane broken before this step gets its rows from the caller's contact code
    store_rows3(a.F + 3 * b0, F);
    store_rows3(a.Ti + 3 * b0, Ti);
    store_rows3(a.Tj + 3 * b0, Tj);
  } else {
    long long k3[W];
    for (int l = 0; l < W; ++l) k3[l] = 3 * kk[l];
    scatter3(a.F, k3, F, live);
    scatter3(a.Ti, k3, Ti, live);
    scatter3(a.Tj, k3, Tj, live);
  }
  if (a.creep_step) {  // each intact bond once (a short block's repeated lanes add +0.0, which changes no sum)
    V& sums = creep_sums[(b0 / W) % kCreepVectors];
    if (whole) {  // (a broken lane adds +0.0)
      sums = sums + sel(live, w, splat(0.0));
      x_max = sel(live & (x_block > x_max), x_block, x_max);
    } else {
      Mask counted;
      for (int l = 0; l < W; ++l) counted[l] = live[l] && b0 + l >= begin && b0 + l < end ? -1 : 0;
      sums = sums + sel(counted, w, splat(0.0));
      x_max = sel(counted & (x_block > x_max), x_block, x_max);
    }
  }
  if (whole) {  // one narrowing store of the W failure modes (kBrokenBond in the broken lanes)
    // each lane's low byte (0-3 or 255) by a byte shuffle: 5 instructions with 4 lanes, where a
    // narrowing conversion took every lane out to a general register (15)
    typedef std::uint8_t LaneBytes __attribute__((vector_size(8 * W)));
    const LaneBytes all = (LaneBytes)(live ? mode : msplat(kBrokenBond));
#if SNOWDEM_HAS_SHUFFLEVECTOR
    typedef std::uint8_t Bytes __attribute__((vector_size(W)));
#if SNOWDEM_SIMD_W == 2
    const Bytes m8 = __builtin_shufflevector(all, all, 0, 8);
#elif SNOWDEM_SIMD_W == 4
    const Bytes m8 = __builtin_shufflevector(all, all, 0, 8, 16, 24);
#else
    const Bytes m8 = __builtin_shufflevector(all, all, 0, 8, 16, 24, 32, 40, 48, 56);
#endif
#else  // GCC before 12: the same bytes to the front of a full-width shuffle, the first W stored
    typedef std::uint8_t LaneIdx __attribute__((vector_size(8 * W)));
    LaneIdx front = {};
    for (int l = 0; l < W; ++l) front[l] = static_cast<std::uint8_t>(8 * l);
    const LaneBytes m8 = __builtin_shuffle(all, front);
#endif
    __builtin_memcpy(a.mode + b0, &m8, W);
  } else {
    for (int l = 0; l < W; ++l) a.mode[kk[l]] = live[l] ? static_cast<std::uint8_t>(mode[l]) : kBrokenBond;
  }
}

// A block at an end of the range, its fields copied (form_lanes): out of line, so that its code
// does not weigh on the registers of the whole blocks' loop (inlined there, the whole bonded
// step ran x0.96, session 23). Unused where the head is formed ahead.
__attribute__((noinline, unused)) void short_block(const BondKernelArgs& a, double inv_T, std::size_t b0,
                                                   std::size_t begin, std::size_t end, const char* ahead,
                                                   V* creep_sums, V& x_max) {
  Head<CopiedFields> h;
  form_head(a, inv_T, b0, begin, end, h);
  block_rest(a, h, b0, begin, end, ahead, creep_sums, x_max);
}

}  // namespace

BondKernelSums SNOWDEM_SIMD_NAME(const BondKernelArgs& a, std::size_t begin, std::size_t end) {
  V creep_sums[kCreepVectors] = {};  // partial sum L of bond_simd.hpp is lane L % W of vector L / W
  V x_max = {};                      // largest creep step of the intact lanes so far
  const double inv_T = 1.0 / a.temperature;
  if (begin >= end) return {};  // (an empty range has no bond for the lanes to repeat)
  // Blocks start at multiples of W (whole tiles' parts); a range need not (a chunk does, but the
  // kernel does not rely on it): its first block may start before begin and its last end after end.
  const std::size_t first = begin / W * W;
  Head<CopiedFields> heads[2];  // with kHeadAhead: this block's and the next one's
  if constexpr (kHeadAhead) form_head(a, inv_T, first, begin, end, heads[0]);
  std::size_t turn = 0;
  for (std::size_t b0 = first; b0 < end; b0 += W) {
    // the bond tiles a few blocks ahead, line by line: a block's first touch of its tile
    // otherwise waits on memory once the bonds no longer fit in the caches (past the range's end
    // too: the next range, often this thread's next chunk, starts there)
    const char* ahead = b0 % kBondTile == 0 && (b0 / kBondTile + kPrefetchTiles + 1) * kBondTile <= a.n_bonds
                            ? reinterpret_cast<const char*>(a.tiles + b0 / kBondTile + kPrefetchTiles)
                            : nullptr;
    prefetch_group(ahead, 0);
    if constexpr (kHeadAhead) {
      if (b0 + W < end) form_head(a, inv_T, b0 + W, begin, end, heads[turn ^ 1]);
      block_rest(a, heads[turn], b0, begin, end, ahead, creep_sums, x_max);
      turn ^= 1;
    } else if (b0 >= begin && b0 + W <= end) {  // a whole block: its fields read in place
      Head<TileFields> h;
      form_head(a, inv_T, b0, begin, end, h);
      block_rest(a, h, b0, begin, end, ahead, creep_sums, x_max);
    } else {
      short_block(a, inv_T, b0, begin, end, ahead, creep_sums, x_max);
    }
  }
  BondKernelSums out;
  for (int L = 0; L < kCreepLanes; ++L) out.creep += creep_sums[L / W][L % W];
  for (int l = 0; l < W; ++l) out.x_max = x_max[l] > out.x_max ? x_max[l] : out.x_max;
  return out;
}

}  // namespace simd
}  // namespace snowdem

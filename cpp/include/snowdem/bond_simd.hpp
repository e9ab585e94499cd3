// Interface of the vectorised kernel for intact bonds (bond_simd_kernel.inc), compiled once per
// instruction set (bond_simd_*.cpp) and chosen at run time, so that a portable wheel still
// uses AVX2 / AVX-512 where the CPU has them. Deliberately free of Eigen and of anything
// inline from the standard library: the AVX translation units must not emit a function that
// the linker could hand to code running on a CPU without those instructions.
//
// The kernel performs exactly the floating-point operations of the scalar kernel, in the same
// order, lane by lane (no FMA contraction, IEEE division and square root), so it gives
// bit-identical results; tests/test_bond_kernel.py checks this for every kernel the CPU runs.
#pragma once

#include <cstddef>
#include <cstdint>

namespace snowdem {
namespace simd {

constexpr int kBondStateDoubles = 13;
// Below this x = 2 M coef dt |s_tr|^2 both kernels relax a stress by a series (bond.hpp,
// relax_ratio_cubic) instead of a division and a square root.
constexpr double kRelaxSeriesLimit = 1e-4;
// Below z = (r_new^2 - r_b^2) / r_b^2, the relative growth of a neck's squared radius in one creep
// update, both kernels grow it by the series of sqrt(1 + z) (bond.hpp, grown_neck_radius).
constexpr double kGrowthSeriesLimit = 1e-4;
// Below y = d^2 / |v|^2 (the part of a strain vector v that a bond's turn in one step moved out
// of its plane, relative) both kernels restore the length of the bond's shear and bending strains
// by a series (bond.hpp, rotate_strains_into_plane) instead of a division and a square root each.
constexpr double kPlaneSeriesLimit = 1e-6;
// Every kernel sums a thread's creep work in this many partial sums, bond k of the thread's
// range [begin, end) into sum k % kCreepLanes, and adds the sums in order at the end:
// the same rounding in the scalar loop and at every vector width, and no chain of dependent
// additions through the bond loop (one per bond before, 5-8 % of the vector kernel's time).
constexpr int kCreepLanes = 8;

// Bonds are stored in tiles of kBondTile (bond_tiles.hpp): each field of a tile's bonds side by
// side, so that a block of W <= kBondTile consecutive bonds loads every field with one vector
// load -- the bond records of before had to be transposed into the lanes and back, 8 x 8 tiles
// of shuffles (benchmarks/README.md, session 12).
// BondTiles (bond_tiles.hpp) copies whole Bond values in and out; the kernels read the tiles.
constexpr int kBondTile = 8;
struct alignas(64) BondTile {
  std::uint32_t pair[kBondTile][2];   // grains i, j
  std::int32_t intact[kBondTile][2];  // intact flag, padding
  // the mechanical state, field by field: radius, length, cap_radius, eps_n, gam_s (3), gam_t,
  // gam_b (3), vp_n, inv_length; then strength_factor and lever_i
  double field[kBondStateDoubles + 2][kBondTile];
};
static_assert(sizeof(BondTile) == 136 * kBondTile, "a tile holds kBondTile bond records of 136 bytes each");
// doubles between the same field of bond k and of bond k + kBondTile
constexpr long long kTileDoubles = sizeof(BondTile) / sizeof(double);
constexpr int kStrengthField = kBondStateDoubles, kLeverField = kBondStateDoubles + 1;

struct BondKernelArgs {
  BondTile* tiles = nullptr;  // the bonds, ceil(nb / kBondTile) tiles (BondTiles::data())
  std::size_t n_bonds = 0;    // all of them (a call updates a range of them)
  // grains, (n, 3) packed
  const double *pos = nullptr, *vel = nullptr, *angvel = nullptr;
  std::size_t n_grains = 0;
  // per-bond outputs of the intact bonds: force on i, torques on i and j (nb, 3); failure mode
  // (0 = none, else BondFailure, booked by the caller); kBrokenBond marks a bond that was
  // broken already (left untouched, for the caller's contact kernel)
  double *F = nullptr, *Ti = nullptr, *Tj = nullptr;
  std::uint8_t *mode = nullptr;
  // law (exact power-law creep with n = 3, rotation on, no dashpots, no aging: the caller
  // uses the scalar kernel otherwise)
  // k_uniaxial, k_shear: the creep coefficients of relax_cubic (bond.hpp) for the physical time
  // the creep update spans; creep_step false: no creep, pressure melting or neck growth in this
  // step (multi-rate creep, SystemConfig::creep_interval)
  double dt = 0, E = 0, G = 0, k_uniaxial = 0, k_shear = 0;
  bool creep_step = true;
  bool growth = false, fracture = false, nominal_fracture = false, pressure_melting = false;
  double temperature = 0, melting_slope = 0, q_over_r = 0;  // pressure melting
  double tensile_strength = 0, compressive_strength = 0, max_radius_ratio = 1, growth_factor = 1;
};

constexpr std::uint8_t kBrokenBond = 255;

// What a kernel call returns besides the bonds: the creep work (J) of its intact bonds, summed as
// kCreepLanes says, and the largest creep step x = 2 M^3 C dt e_tr^2 of their four components in a
// creep update (0 in a step without one; a max, so the order does not matter).
struct BondKernelSums {
  double creep = 0.0, x_max = 0.0;
};

// Update the intact bonds among [begin, end). W lanes per instruction: 2 (SSE2), 4 (AVX2), 8 (AVX-512).
BondKernelSums bond_kernel_sse2(const BondKernelArgs& a, std::size_t begin, std::size_t end);
// the SSE2 kernel with the head one block ahead (tests only: SNOWDEM_BOND_KERNEL=sse2-ahead)
BondKernelSums bond_kernel_sse2_ahead(const BondKernelArgs& a, std::size_t begin, std::size_t end);
BondKernelSums bond_kernel_avx2(const BondKernelArgs& a, std::size_t begin, std::size_t end);
BondKernelSums bond_kernel_avx512(const BondKernelArgs& a, std::size_t begin, std::size_t end);

}  // namespace simd
}  // namespace snowdem

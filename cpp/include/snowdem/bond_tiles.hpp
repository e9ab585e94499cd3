// The list of bonds, stored in tiles of simd::kBondTile bonds field by field (simd::BondTile,
// bond_simd.hpp) so that the vectorised kernel loads a block of bonds' state with one vector
// load per field and no transpose. Everything outside the kernels reads and writes whole Bond
// values (get / set): the layout is this class's business only.
#pragma once

#include <cstddef>
#include <vector>

#include "snowdem/bond.hpp"
#include "snowdem/bond_simd.hpp"

namespace snowdem {

class BondTiles {
 public:
  std::size_t size() const { return n_; }
  void reserve(std::size_t n) { tiles_.reserve((n + simd::kBondTile - 1) / simd::kBondTile); }

  Bond get(std::size_t k) const {
    const simd::BondTile& t = tiles_[k / simd::kBondTile];
    const std::size_t l = k % simd::kBondTile;
    Bond b;
    b.i = t.pair[l][0];
    b.j = t.pair[l][1];
    b.intact = t.intact[l][0];
    double* f[kFields];
    fields(b, f);
    for (int c = 0; c < kFields; ++c) *f[c] = t.field[c][l];
    return b;
  }
  void set(std::size_t k, const Bond& b) {
    simd::BondTile& t = tiles_[k / simd::kBondTile];
    const std::size_t l = k % simd::kBondTile;
    t.pair[l][0] = b.i;
    t.pair[l][1] = b.j;
    t.intact[l][0] = b.intact;
    const double* f[kFields];
    fields(b, f);
    for (int c = 0; c < kFields; ++c) t.field[c][l] = *f[c];
  }
  void push_back(const Bond& b) {
    if (n_ % simd::kBondTile == 0) tiles_.emplace_back();  // zeros: a lane past the last bond is never read
    set(n_++, b);
  }
  // only what the topology and the per-step loops over all bonds ask for, without a whole copy
  std::uint32_t first(std::size_t k) const { return tiles_[k / simd::kBondTile].pair[k % simd::kBondTile][0]; }
  std::uint32_t second(std::size_t k) const { return tiles_[k / simd::kBondTile].pair[k % simd::kBondTile][1]; }
  bool intact(std::size_t k) const { return tiles_[k / simd::kBondTile].intact[k % simd::kBondTile][0] != 0; }

  std::vector<Bond> to_vector() const {
    std::vector<Bond> v(n_);
    for (std::size_t k = 0; k < n_; ++k) v[k] = get(k);
    return v;
  }
  static BondTiles from_vector(const std::vector<Bond>& v) {
    BondTiles t;
    t.reserve(v.size());
    for (const Bond& b : v) t.push_back(b);
    return t;
  }

  simd::BondTile* data() { return tiles_.data(); }
  std::size_t memory_bytes() const { return tiles_.capacity() * sizeof(simd::BondTile); }

 private:
  static constexpr int kFields = simd::kBondStateDoubles + 2;
  // a Bond's doubles in the order of BondTile::field (B: Bond or const Bond, D: double or const double)
  template <class B, class D>
  static void fields(B& b, D** f) {
    D* const at[kFields] = {&b.radius, &b.length, &b.cap_radius, &b.eps_n, &b.gam_s[0], &b.gam_s[1],
                                 &b.gam_s[2], &b.gam_t, &b.gam_b[0], &b.gam_b[1], &b.gam_b[2], &b.vp_n,
                                 &b.inv_length, &b.strength_factor, &b.lever_i};
    for (int c = 0; c < kFields; ++c) f[c] = at[c];
  }
  std::vector<simd::BondTile> tiles_;
  std::size_t n_ = 0;
};

}  // namespace snowdem

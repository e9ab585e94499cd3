// The order of the bond list: at a neighbour-list rebuild the broken bonds are moved behind the
// intact ones. The vectorised kernel updates whole blocks of bonds, a broken bond's lane
// computing for nothing; with 28-33 % of the bonds broken (a compressed sample past its peak) the
// step ran at x0.76-0.86 of the speed it has with them behind the intact ones, where the kernel
// skips them and the bond loop runs them as the collision contacts they are (benchmarks/README.md,
// session 21).
//
// The order is a function of which bonds are broken only: the intact bonds by their lasting
// index (System::bond_id), then the broken ones by theirs. It keeps the bonds' spatial order
// within both groups. A compaction changes the order in which the gather adds each grain's
// bond forces where a broken bond touches: against a run that does not compact, results differ
// by rounding, which like any change of rounding can grow over a long brittle run
// (docs/numerics.md, "Determinism").
#include <cstdint>
#include <vector>

#include "snowdem/system.hpp"

namespace snowdem {

namespace {

// Compact once this share of the bonds sits out of place (and at least one tile's worth): a
// compaction is a pass over the bonds and their topology, a misplaced bond a lane (or, healed, the
// scalar code) in every step until the next one. A choice, not tuned: with nothing broken the
// scan at each rebuild cost nothing measurable (benchmarks/README.md, session 21).
constexpr std::size_t kCompactionShare = 64;  // 1 / 64 of the bonds
constexpr std::size_t kCompactionMin = simd::kBondTile;

}  // namespace

// Out of place: a broken bond outside the tail (a lane of the kernel) or an intact one in it
// (healed since; the scalar code runs it). A scan of the intact flags, at rebuilds only.
bool System::bonds_need_compaction_() const {
  if (!bond_compaction_) return false;
  const std::size_t nb = bonds_.size();
  std::size_t misplaced = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    const bool in_tail = k >= broken_tail_begin_ && k < broken_tail_end_;
    misplaced += bonds_.intact(k) == in_tail ? 1 : 0;
  }
  return misplaced >= kCompactionMin && misplaced * kCompactionShare >= nb;
}

void System::compact_bonds_() {
  const std::size_t nb = bonds_.size();
  std::vector<std::uint32_t> slot_of(nb);  // lasting index -> slot
  std::size_t n_intact = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    slot_of[bond_id_[k]] = static_cast<std::uint32_t>(k);
    n_intact += bonds_.intact(k) ? 1 : 0;
  }
  BondTiles tiles;
  tiles.reserve(nb);
  std::vector<std::uint32_t> broken;  // slots of the broken bonds, by lasting index
  broken.reserve(nb - n_intact);
  std::vector<std::uint32_t> order;  // order[new slot] = old slot
  order.reserve(nb);
  for (std::size_t id = 0; id < nb; ++id) {
    const std::uint32_t k = slot_of[id];
    (bonds_.intact(k) ? order : broken).push_back(k);
  }
  order.insert(order.end(), broken.begin(), broken.end());
  std::vector<BondHistory> history(nb);
  std::vector<std::uint32_t> ids(nb);
  // the force rows go with their bonds (the next bond pass rewrites them all), the two padding
  // rows stay last
  std::vector<Vec3> F(bond_F_.size()), Ti(bond_Ti_.size()), Tj(bond_Tj_.size());
  for (std::size_t s = 0; s < nb; ++s) {
    const std::uint32_t k = order[s];
    tiles.push_back(bonds_.get(k));
    history[s] = bond_history_[k];
    ids[s] = bond_id_[k];
    F[s] = bond_F_[k];
    Ti[s] = bond_Ti_[k];
    Tj[s] = bond_Tj_[k];
  }
  bonds_ = std::move(tiles);
  bond_history_ = std::move(history);
  bond_id_ = std::move(ids);
  bond_F_ = std::move(F);
  bond_Ti_ = std::move(Ti);
  bond_Tj_ = std::move(Tj);
  broken_tail_begin_ = n_intact;
  broken_tail_end_ = nb;
  ++bond_compactions_;
  rebuild_bond_topology_();  // incidence rows and gather slots by the new slots
}

}  // namespace snowdem

// Full System state to and from a byte string, for checkpoints: grains, contact list with
// tangential histories, bonds with their strains and areas, walls with their histories,
// clocks, energy ledger and the switches that can change during a run. Restoring into a
// System built from the same sample, configuration and loader gives a bit-identical
// continuation (same build, same thread count).
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "snowdem/system.hpp"

namespace snowdem {

namespace {

constexpr std::uint64_t kMagic = 0x534E4F5744454D31ULL;  // "SNOWDEM1"
// 2: a checksum closes the state; 3: bonds split into Bond and BondHistory; 4: Bond keeps
// 1 / length and the lever of grain i instead of a running age; 5: the creep time pending
// (multi-rate creep) and the largest creep step so far; 6: Bond without the viscoplastic shear,
// torsion and bending strains (nothing read them); 7: the largest (N - 1) x of multi-rate creep,
// the steps gathered since the last creep update and the automatic interval; 8: the bonds' order
// (bond_order.cpp): each slot's lasting index, the broken tail and the count of compactions
constexpr std::uint32_t kStateVersion = 8;
// Versions 4 (before multi-rate creep: no creep time pending), 5, 6 and 7 are read too (their
// bonds in the order of their lasting indices, no tail).
constexpr std::uint32_t kOldestStateVersion = 4;

// Bond as versions 4 and 5 stored it: with the three unused viscoplastic strains after vp_n.
struct BondRecordV5 {
  std::uint32_t i, j;
  std::int32_t intact, unused;
  double radius, length, cap_radius, eps_n, gam_s[3], gam_t, gam_b[3], vp_n, vp_s, vp_t, vp_b, inv_length,
      strength_factor, lever_i;
};
static_assert(sizeof(BondRecordV5) == 160, "the bond record of checkpoint versions 4 and 5");

Bond from_v5(const BondRecordV5& o) {
  Bond b;
  b.i = o.i; b.j = o.j; b.intact = o.intact;
  b.radius = o.radius; b.length = o.length; b.cap_radius = o.cap_radius; b.eps_n = o.eps_n;
  b.gam_s = Vec3(o.gam_s[0], o.gam_s[1], o.gam_s[2]);
  b.gam_t = o.gam_t;
  b.gam_b = Vec3(o.gam_b[0], o.gam_b[1], o.gam_b[2]);
  b.vp_n = o.vp_n; b.inv_length = o.inv_length; b.strength_factor = o.strength_factor; b.lever_i = o.lever_i;
  return b;
}

// 64-bit FNV-1a over the state bytes: any damaged or truncated state is refused before it is
// parsed (a flipped bit in an energy term was otherwise read back as inf: found by fuzzing).
std::uint64_t fnv1a(const char* p, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t k = 0; k < n; ++k) {
    h ^= static_cast<unsigned char>(p[k]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// The state records are plain aggregates of doubles and integers (Eigen fixed-size vectors
// included), copied byte for byte; a checkpoint is only read by the same build.
struct Writer {
  std::string out;
  template <class T> void pod(const T& v) { out.append(reinterpret_cast<const char*>(&v), sizeof(T)); }
  template <class T> void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    out.append(s);
  }
};

struct Reader {
  const std::string& in;
  std::size_t at = 0;
  void need(std::size_t n) const {
    if (at + n > in.size()) throw std::invalid_argument("checkpoint data is truncated");
  }
  template <class T> void pod(T& v) {
    need(sizeof(T));
    std::memcpy(static_cast<void*>(&v), in.data() + at, sizeof(T));  // (T: trivially copyable values, Eigen vectors among them)
    at += sizeof(T);
  }
  template <class T> void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    if (n > (in.size() - at) / sizeof(T)) throw std::invalid_argument("checkpoint data is truncated or damaged");
    v.resize(n);
    if (n) std::memcpy(static_cast<void*>(v.data()), in.data() + at, sizeof(T) * n);
    at += sizeof(T) * n;
  }
  void str(std::string& s) {
    std::uint64_t n = 0;
    pod(n);
    if (n > in.size() - at) throw std::invalid_argument("checkpoint data is truncated or damaged");
    s.assign(in.data() + at, n);
    at += n;
  }
};

}  // namespace

std::string System::save_state() const {
  Writer w;
  w.pod(kMagic);
  w.pod(kStateVersion);
  w.pod<std::uint64_t>(st_.n);
  w.vec(st_.pos); w.vec(st_.vel); w.vec(st_.angvel); w.vec(st_.force); w.vec(st_.torque);
  w.vec(st_.ext_force); w.vec(st_.ext_torque); w.vec(st_.fixed); w.vec(st_.quat);
  w.vec(st_.inv_mass); w.vec(st_.inv_inertia);
  w.vec(nl_.pi); w.vec(nl_.pj); w.vec(nl_.first); w.vec(nl_.as_second.first); w.vec(nl_.as_second.items);
  w.vec(nl_.hist); w.vec(nl_.ref_pos); w.pod<std::uint64_t>(nl_.builds);
  w.vec(bonds_.to_vector());  // the records of before the tiles: the file format is unchanged
  w.vec(bond_history_);
  w.pod<std::uint64_t>(walls_.size());
  for (const Wall& wl : walls_) {
    w.pod(wl.kind); w.str(wl.name); w.pod(wl.point); w.pod(wl.normal); w.pod(wl.radius); w.pod(wl.velocity);
    w.pod(wl.material); w.pod(wl.law); w.pod(wl.force); w.pod(wl.work); w.pod(wl.displacement);
    w.vec(wl.hist); w.vec(wl.candidates);
  }
  w.pod(dt_); w.pod(dt_crit_); w.str(dt_crit_mode_); w.pod(time_); w.pod(physical_time_); w.pod(time_scale_);
  w.pod(step_); w.pod(ledger_); w.pod(bonds_formed_); w.pod(dt_reductions_); w.pod(energy_ref_);
  w.pod(energy_scale_); w.pod(energy_ref_set_); w.pod(forces_valid_); w.pod(dt_auto_);
  w.pod(cfg_.physics); w.pod(cfg_.local_damping); w.pod(cfg_.gravity);
  w.pod(pair_law_); w.pod(bond_law_.creep); w.pod(bond_law_.growth); w.pod(bond_law_.fracture);
  w.pod(bond_law_.pressure_melting); w.pod(bond_law_.rotation); w.pod(bond_law_.aging);
  w.pod(bond_law_.heal); w.pod(bond_law_.inv_time_scale); w.pod(bonds_healed_);
  w.pod(creep_pending_); w.pod(creep_x_max_);
  w.pod(creep_split_max_); w.pod(creep_steps_pending_); w.pod(creep_interval_now_);
  w.vec(bond_id_); w.pod<std::uint64_t>(broken_tail_begin_); w.pod<std::uint64_t>(broken_tail_end_);
  w.pod(bond_compactions_);
  w.pod(fnv1a(w.out.data(), w.out.size()));
  return w.out;
}

// A failed restore leaves the System as it was.
void System::load_state(const std::string& data) {
  const std::string backup = save_state();
  try {
    load_state_(data);
  } catch (...) {
    load_state_(backup);
    throw;
  }
}

namespace {
void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("checkpoint state is damaged: " + what);
}
bool csr_ok(const std::vector<std::uint32_t>& first, std::size_t rows, std::size_t items) {
  if (first.size() != rows + 1 || first[0] != 0 || first[rows] != items) return false;
  for (std::size_t r = 0; r < rows; ++r)
    if (first[r] > first[r + 1]) return false;
  return true;
}
}  // namespace

void System::load_state_(const std::string& full) {
  std::uint64_t magic = 0, n = 0, sum = 0;
  std::uint32_t version = 0;
  if (full.size() < sizeof(magic) + sizeof(version) + sizeof(sum))
    throw std::invalid_argument("checkpoint data is truncated");
  std::memcpy(&magic, full.data(), sizeof(magic));
  if (magic != kMagic) throw std::invalid_argument("not a snowdem checkpoint (bad magic number)");
  std::memcpy(&version, full.data() + sizeof(magic), sizeof(version));
  if (version < kOldestStateVersion || version > kStateVersion)
    throw std::invalid_argument("checkpoint state version " + std::to_string(version) + " is not supported (this build reads " +
                                std::to_string(kOldestStateVersion) + " to " + std::to_string(kStateVersion) + ")");
  std::memcpy(&sum, full.data() + full.size() - sizeof(sum), sizeof(sum));
  if (sum != fnv1a(full.data(), full.size() - sizeof(sum)))
    throw std::invalid_argument("checkpoint data is truncated or damaged (checksum mismatch)");
  const std::string data = full.substr(0, full.size() - sizeof(sum));
  Reader r{data};
  r.pod(magic);
  r.pod(version);
  r.pod(n);
  if (n != st_.n)
    throw std::invalid_argument("checkpoint holds " + std::to_string(n) + " grains but this System has " +
                                std::to_string(st_.n) + ": restore into a System built from the same sample");
  ParticleState st = st_;
  r.vec(st.pos); r.vec(st.vel); r.vec(st.angvel); r.vec(st.force); r.vec(st.torque);
  r.vec(st.ext_force); r.vec(st.ext_torque); r.vec(st.fixed); r.vec(st.quat);
  r.vec(st.inv_mass); r.vec(st.inv_inertia);
  NeighborList nl;
  std::uint64_t builds = 0;
  r.vec(nl.pi); r.vec(nl.pj); r.vec(nl.first); r.vec(nl.as_second.first); r.vec(nl.as_second.items);
  r.vec(nl.hist); r.vec(nl.ref_pos); r.pod(builds);
  nl.builds = builds;
  std::vector<Bond> bonds;
  std::vector<BondHistory> bond_history;
  if (version >= 6) {
    r.vec(bonds);
  } else {
    std::vector<BondRecordV5> old;
    r.vec(old);
    for (const BondRecordV5& o : old) bonds.push_back(from_v5(o));
  }
  r.vec(bond_history);
  std::uint64_t nw = 0;
  r.pod(nw);
  std::vector<Wall> walls(nw);
  for (Wall& wl : walls) {
    r.pod(wl.kind); r.str(wl.name); r.pod(wl.point); r.pod(wl.normal); r.pod(wl.radius); r.pod(wl.velocity);
    r.pod(wl.material); r.pod(wl.law); r.pod(wl.force); r.pod(wl.work); r.pod(wl.displacement);
    r.vec(wl.hist); r.vec(wl.candidates);
  }
  r.pod(dt_); r.pod(dt_crit_); r.str(dt_crit_mode_); r.pod(time_); r.pod(physical_time_); r.pod(time_scale_);
  r.pod(step_); r.pod(ledger_); r.pod(bonds_formed_); r.pod(dt_reductions_); r.pod(energy_ref_);
  r.pod(energy_scale_); r.pod(energy_ref_set_); r.pod(forces_valid_); r.pod(dt_auto_);
  r.pod(cfg_.physics); r.pod(cfg_.local_damping); r.pod(cfg_.gravity);
  r.pod(pair_law_); r.pod(bond_law_.creep); r.pod(bond_law_.growth); r.pod(bond_law_.fracture);
  r.pod(bond_law_.pressure_melting); r.pod(bond_law_.rotation); r.pod(bond_law_.aging);
  r.pod(bond_law_.heal); r.pod(bond_law_.inv_time_scale); r.pod(bonds_healed_);
  creep_pending_ = 0.0;
  creep_x_max_ = 0.0;
  if (version >= 5) {
    r.pod(creep_pending_);
    r.pod(creep_x_max_);
  }
  const long N = cfg_.creep_interval;
  if (version >= 7) {
    r.pod(creep_split_max_); r.pod(creep_steps_pending_); r.pod(creep_interval_now_);
  } else {
    // before version 7 only a fixed interval existed: its updates fall on the multiples of N and
    // each spanned N steps (an automatic interval starts again from 1)
    creep_split_max_ = creep_x_max_ * static_cast<double>(N - 1) / static_cast<double>(N);
    creep_steps_pending_ = creep_pending_ > 0.0 ? step_ % N : 0;
    creep_interval_now_ = 1;
  }
  std::vector<std::uint32_t> bond_id;
  std::uint64_t tail_begin = 0, tail_end = 0;
  long compactions = 0;
  if (version >= 8) {
    r.vec(bond_id); r.pod(tail_begin); r.pod(tail_end); r.pod(compactions);
  } else {
    for (std::size_t k = 0; k < bonds.size(); ++k) bond_id.push_back(static_cast<std::uint32_t>(k));
  }
  if (r.at != data.size()) throw std::invalid_argument("checkpoint data has trailing bytes: damaged");
  // structure: every array the size of the grains, every index in range (a damaged state must
  // not send the force loops out of bounds)
  for (std::size_t sz : {st.pos.size(), st.vel.size(), st.angvel.size(), st.force.size(), st.torque.size(),
                         st.ext_force.size(), st.ext_torque.size(), st.fixed.size(), st.inv_mass.size(),
                         st.inv_inertia.size(), nl.ref_pos.size()})
    check(sz == n, "a grain array has the wrong length");
  check(st.quat.size() == 4 * n, "orientations have the wrong length");
  const std::size_t np = nl.pi.size();
  check(nl.pj.size() == np && nl.hist.size() == np && nl.as_second.items.size() == np, "pair list lengths differ");
  check(csr_ok(nl.first, n, np) && csr_ok(nl.as_second.first, n, np), "pair list rows");
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = nl.first[i]; k < nl.first[i + 1]; ++k)
      check(nl.pi[k] == i && nl.pj[k] > i && nl.pj[k] < n, "pair indices");
  for (std::uint32_t k : nl.as_second.items) check(k < np, "pair reverse index");
  for (const Bond& b : bonds)
    check(b.i < n && b.j < n && b.i != b.j, "bond grain indices");
  check(bond_history.size() == bonds.size(), "bond histories");
  {
    check(bond_id.size() == bonds.size(), "bond indices");
    std::vector<std::uint8_t> seen(bonds.size(), 0);
    for (std::uint32_t id : bond_id) {
      check(id < bonds.size() && !seen[id], "bond indices");
      seen[id] = 1;
    }
    check(tail_begin <= tail_end && tail_end <= bonds.size() && compactions >= 0, "broken bonds' tail");
  }
  for (const Wall& wl : walls) {
    check(wl.kind == WallKind::Plane || wl.kind == WallKind::Cylinder, "wall kind");
    check(wl.hist.size() == n, "wall contact histories");
    for (std::uint32_t c : wl.candidates) check(c < n, "wall candidate index");
  }
  check(std::isfinite(dt_) && dt_ > 0.0 && dt_crit_ > 0.0 && std::isfinite(time_scale_) && time_scale_ >= 1.0,
        "time step or time scale");
  check(std::isfinite(creep_pending_) && creep_pending_ >= 0.0, "creep time pending");
  check(std::isfinite(creep_x_max_) && creep_x_max_ >= 0.0, "largest creep step");
  check(std::isfinite(creep_split_max_) && creep_split_max_ >= 0.0, "largest creep split");
  check(creep_steps_pending_ >= 0 && creep_steps_pending_ <= kMaxCreepInterval, "creep steps pending");
  check(creep_interval_now_ >= 1 && creep_interval_now_ <= N, "automatic creep interval");
  st_ = std::move(st);
  nl_ = std::move(nl);
  bonds_ = BondTiles::from_vector(bonds);
  bond_history_ = std::move(bond_history);
  bond_id_ = std::move(bond_id);
  broken_tail_begin_ = tail_begin;
  broken_tail_end_ = tail_end;
  bond_compactions_ = compactions;
  walls_ = std::move(walls);
  wall_slots_valid_ = false;
  rebuild_bond_topology_();
  reset_pair_slots_();
}

}  // namespace snowdem

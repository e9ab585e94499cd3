// Force kernels for grain-grain contacts and grain-wall contacts, the deterministic gather of
// per-interaction forces onto grains, and global (Cundall) damping.
//
// Every pair (and bond) writes its force and the two torques into its own slot; each grain
// then sums its slots in a fixed order. No atomics in the sums (one flag only: a contact is ready
// to sinter), and the result is bit-identical for any number of threads.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

#include "snowdem/system.hpp"

#include "snowdem/parallel.hpp"

namespace snowdem {

template <ContactLawKind L>
void System::pair_forces_() {
  const std::size_t np = nl_.size();
  const double dt = dt_;
  const Vec3* pos = st_.pos.data();
  const Vec3* vel = st_.vel.data();
  const Vec3* w = st_.angvel.data();
  const double* rad = st_.radius.data();
  const double* mass = st_.mass.data();
  const bool form = cfg_.physics.bond_formation && dt > 0.0;
  const double t_form = cfg_.bond_formation_time;
  std::uint8_t* live = pair_live_.data();
  std::atomic<bool> forming{false};  // any contact flagged to sinter (form_bonds_ turns them into bonds after the bonds' step)
  // The pairs in chunks of kPairChunk, balanced between the threads as they go (chunks.hpp), each
  // chunk's dissipation in its own slot, added in chunk order below: a thread held up by the host
  // no longer keeps its partner waiting for its static half, and the ledger is the same to the
  // bit for any thread count (with the per-thread sums of before it was not).
  pair_chunks_.reset(np, kPairChunk, nthreads_);
  pair_dissipation_.assign(pair_chunks_.chunks(), Dissipation());
  parallel_region(nthreads_, [&] {
    const int t = thread_id();
    bool flagged = false;
    std::size_t c, k_begin, k_end;
    while (pair_chunks_.next(t, c, k_begin, k_end)) {
      Dissipation dis;  // the chunk's, stored into its slot at the end
      for (std::size_t k = k_begin; k < k_end; ++k) {
        ContactHistory& h = nl_.hist[k];
        const std::uint32_t i = nl_.pi[k], j = nl_.pj[k];
        const Vec3 dx = pos[j] - pos[i];
        const double rs = rad[i] + rad[j];
        const double d2 = dx.squaredNorm();
        // apart and not touching before (or bonded): nothing to do, without a look at the history
        if (!live[k] && d2 >= rs * rs) continue;
        if ((h.flags & ContactHistory::kBonded) || (d2 >= rs * rs && !(h.flags & ContactHistory::kTouching))) {
          if (live[k]) clear_pair_slots_(k);  // zeroed once, when the pair stops carrying force
          continue;
        }
        const double dist = std::sqrt(d2);
        ContactKinematics kin;
        kin.overlap = rs - dist;
        kin.n = dx / dist;
        const double li = rad[i] - 0.5 * kin.overlap, lj = rad[j] - 0.5 * kin.overlap;
        kin.vrel = (vel[j] - w[j].cross(lj * kin.n)) - (vel[i] + w[i].cross(li * kin.n));
        kin.R_eff = rad[i] * rad[j] / rs;
        kin.m_eff = mass[i] * mass[j] / (mass[i] + mass[j]);
        Vec3 F;
        if (contact_force<L>(pair_law_, kin, dt, h, F, dis)) {
          const Vec3 nxF = kin.n.cross(F);
          pair_F_[k] = F;
          pair_Ti_[k] = li * nxF;
          pair_Tj_[k] = lj * nxF;
          live[k] = 1;
          if (form && h.age >= t_form) {
            h.flags |= ContactHistory::kFormBond;
            flagged = true;
          }
        } else if (live[k]) {
          clear_pair_slots_(k);
        }
      }
      pair_dissipation_[c] = dis;
    }
    if (flagged) forming.store(true, std::memory_order_relaxed);
  });
  bonds_forming_ = forming.load(std::memory_order_relaxed);
  for (const Dissipation& d : pair_dissipation_) {
    ledger_.friction += d.friction;
    ledger_.plastic += d.plastic;
    ledger_.contact_damping += d.damping;
  }
}

// A pair's slots hold its force and torques while it touches and zeros otherwise; pair_live_
// says which (1: the slots may hold a force), so that the many pairs of the Verlet list that do
// not touch cost neither stores here nor loads in the gather. A pair whose history says touching
// and not bonded is always live: a pair that is not live and apart needs no look at its history.
void System::reset_pair_slots_() {
  pair_F_.assign(nl_.size(), Vec3::Zero());
  pair_Ti_.assign(nl_.size(), Vec3::Zero());
  pair_Tj_.assign(nl_.size(), Vec3::Zero());
  pair_live_.resize(nl_.size());
  for (std::size_t k = 0; k < nl_.size(); ++k) {
    const std::uint32_t f = nl_.hist[k].flags;
    pair_live_[k] = (f & ContactHistory::kTouching) && !(f & ContactHistory::kBonded);
  }
}

void System::clear_pair_slots_(std::size_t k) {
  pair_F_[k].setZero();
  pair_Ti_[k].setZero();
  pair_Tj_[k].setZero();
  pair_live_[k] = 0;
}

// One wall's contacts, inside the parallel region of walls_and_gather_ (an orphaned loop that
// does not wait: each wall writes only its own slots), in chunks of kWallChunk candidates, each
// chunk's dissipation in its own slot of `dis` (so that the sums do not depend on the threads).
template <ContactLawKind L>
void System::wall_forces_(Wall& wall, Dissipation* dis) {
  const std::size_t nc = wall.candidates.size(), chunks = (nc + kWallChunk - 1) / kWallChunk;
  const double dt = dt_;
  Vec3* F_slot = wall_F_.data() + wall.slot_begin;
  Vec3* T_slot = wall_T_.data() + wall.slot_begin;
  std::uint8_t* live = wall_live_.data() + wall.slot_begin;
#pragma omp for schedule(static) nowait
  for (std::size_t q = 0; q < chunks; ++q) {
    Dissipation d;
    const std::size_t c_end = std::min(nc, (q + 1) * kWallChunk);
    for (std::size_t c = q * kWallChunk; c < c_end; ++c) {
      const std::uint32_t i = wall.candidates[c];
      ContactHistory& h = wall.hist[i];
      live[c] = 0;
      double ov, lever;
      ContactKinematics kin;
      wall_geometry(wall, st_.pos[i], st_.radius[i], ov, kin.n, lever);
      if (ov <= 0.0 && !(h.flags & ContactHistory::kTouching)) continue;
      kin.overlap = ov;
      // the wall is "grain j": contact point velocity of the wall minus the grain's
      kin.vrel = wall.velocity - (st_.vel[i] + st_.angvel[i].cross(lever * kin.n));
      kin.R_eff = st_.radius[i];
      kin.m_eff = st_.mass[i];
      Vec3 F;
      if (contact_force<L>(wall.law, kin, dt, h, F, d)) {
        F_slot[c] = F;
        T_slot[c] = lever * kin.n.cross(F);
        live[c] = 1;
      }
    }
    dis[q] = d;
  }
}

// Each grain's slots in wall order, and each wall's first slot: rebuilt whenever the
// candidate lists change (neighbour builds, walls added or removed, checkpoints restored).
void System::index_wall_slots_() {
  const std::size_t n = st_.n;
  std::size_t total = 0;
  wall_chunk_first_.assign(walls_.size() + 1, 0);  // each wall's chunks of candidates (wall_forces_)
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    Wall& w = walls_[k];
    w.slot_begin = total;
    total += w.candidates.size();
    wall_chunk_first_[k + 1] = wall_chunk_first_[k] + (w.candidates.size() + kWallChunk - 1) / kWallChunk;
  }
  wall_F_.assign(total, Vec3::Zero());
  wall_T_.assign(total, Vec3::Zero());
  wall_live_.assign(total, 0);
  std::vector<std::uint32_t>& first = wall_slots_.first;
  first.assign(n + 1, 0);
  for (const Wall& w : walls_)
    for (std::uint32_t i : w.candidates) ++first[i + 1];
  for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  wall_slots_.items.resize(total);
  std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
  for (const Wall& w : walls_)  // walls in order: a grain's slots come in wall order
    for (std::size_t c = 0; c < w.candidates.size(); ++c)
      wall_slots_.items[fill[w.candidates[c]]++] = static_cast<std::uint32_t>(w.slot_begin + c);
  wall_slots_valid_ = true;
}

// The walls' contacts, then each grain's sum of its slots in a fixed order (pairs as first
// grain, as second grain, bonds likewise, walls in wall order) with gravity, Cundall damping
// and -- in a step -- the second half kick: one parallel region, where these were one per wall
// and three more (a short step is dominated by the regions' start and end).
System::GatherSums System::walls_and_gather_(bool kick, double h, bool drift_next) {
  if (!wall_slots_valid_) index_wall_slots_();
  const std::size_t nw = walls_.size();
  const bool damp = cfg_.local_damping > 0.0;
  wall_dissipation_.assign(wall_chunk_first_[nw], Dissipation());  // one slot per chunk of candidates
  // the grains in chunks balanced between the threads as they go (chunks.hpp), each chunk's
  // sums in its own slot
  grain_chunks_.reset(st_.n, kGrainChunk, nthreads_);
  gather_sums_.assign(grain_chunks_.chunks(), GatherSums());
  // the next step's first half kick and drift, chunk by chunk right after the chunk's gather
  // (its grains still in this core's cache), with the time step as the next step will read it
  if (drift_next) step_partials_.assign(grain_chunks_.chunks(), StepPartial());
  const double h_next = 0.5 * dt_;
  const double max_speed2 = cfg_.max_speed * cfg_.max_speed;
  parallel_region(nthreads_, [&] {
    const std::size_t t = static_cast<std::size_t>(thread_id());
    for (std::size_t k = 0; k < nw; ++k) {
      Wall& w = walls_[k];
      Dissipation* dis = wall_dissipation_.data() + wall_chunk_first_[k];
      if (w.law.kind == ContactLawKind::Hertz) wall_forces_<ContactLawKind::Hertz>(w, dis);
      else wall_forces_<ContactLawKind::Ice>(w, dis);
    }
#pragma omp barrier
    std::size_t c, begin, end;
    while (grain_chunks_.next(static_cast<int>(t), c, begin, end)) {
      if (external_loads_) gather_grains_choose_<true>(damp, kick, h, begin, end, gather_sums_[c]);
      else gather_grains_choose_<false>(damp, kick, h, begin, end, gather_sums_[c]);
      // a chunk with a non-finite grain or one above max_speed is left for the next step
      // (check_health_ stops the run first), so that no position turns non-finite before the
      // step that made the NaN ends and the grain the error names stands where that step left it
      if (drift_next && gather_sums_[c].bad == 0 && gather_sums_[c].vmax2 <= max_speed2)
        drift_chunk_(h_next, begin, end, step_partials_[c]);
    }
  });
  const double dt = dt_;
  for (std::size_t k = 0; k < nw; ++k) {
    Wall& w = walls_[k];
    Vec3 on_grains = Vec3::Zero();
    for (std::size_t c = 0; c < w.candidates.size(); ++c)
      if (wall_live_[w.slot_begin + c]) on_grains += wall_F_[w.slot_begin + c];
    w.force = -on_grains;
    const double work = on_grains.dot(w.velocity) * dt;  // work of the wall on the grains
    w.work += work;
    ledger_.wall_work += work;
    for (std::size_t q = wall_chunk_first_[k]; q < wall_chunk_first_[k + 1]; ++q) {
      const Dissipation& d = wall_dissipation_[q];
      ledger_.friction += d.friction;
      ledger_.plastic += d.plastic;
      ledger_.contact_damping += d.damping;
    }
  }
  GatherSums all;
  for (const GatherSums& sums : gather_sums_) {  // in chunk order, into the ledger chunk by chunk
    if (damp) ledger_.global_damping += sums.damping;
    all.damping += sums.damping;
    all.vmax2 = std::max(all.vmax2, sums.vmax2);
    all.bad += sums.bad;
  }
  return all;
}

// Each grain's forces from its slots (in the parallel region of walls_and_gather_, one chunk of
// grains [begin, end)), with Cundall damping (kDamp), the second half kick
// (kKick) and the applied loads (kExternal: without them the two arrays are not read) as
// compile-time choices, so that the common loop carries no branch for them.
template <bool kDamp, bool kKick, bool kExternal>
void System::gather_grains_(double h, std::size_t begin, std::size_t end, GatherSums& sums) {
  const Vec3 g = cfg_.gravity;
  const bool rot = cfg_.physics.rotation;
  const std::uint8_t* live = pair_live_.data();
  const std::uint8_t* wlive = wall_live_.data();
  // Cundall's local non-viscous damping: each force component is reduced by a fraction of its
  // magnitude against the grain's velocity. Rate independent, so it does not bias the
  // quasi-static path; off by default (verification cases are undamped).
  const double a = cfg_.local_damping;
  const double dt = dt_;
  // raw pointers, so that the stores through them do not make the compiler reload every
  // array's address from the System at each grain
  Vec3* __restrict force = st_.force.data();
  Vec3* __restrict torque = st_.torque.data();
  Vec3* __restrict vel = st_.vel.data();
  Vec3* __restrict spin = st_.angvel.data();
  const Vec3* __restrict pos = st_.pos.data();
  const double* __restrict mass = st_.mass.data();
  const double* __restrict inv_m = st_.inv_mass.data();
  const double* __restrict inv_I = st_.inv_inertia.data();
  GatherSums s;
  const bool slots = gather_slots_;
  const std::uint32_t K = slots ? System::kGatherSlots : 0;  // rows a grain's bond slots hold per side
  double probe = 0.0;  // the kicked grains' finiteness, summed (below)
  for (std::size_t p = begin; p < end; ++p) {
    Vec3 F = mass[p] * g;
    Vec3 T = Vec3::Zero();
    if (kExternal) {
      F += st_.ext_force[p];
      T = st_.ext_torque[p];
    }
    // pairs whose slots hold zeros add nothing: one byte read instead of two slots
    for (std::uint32_t k = nl_.first[p]; k < nl_.first[p + 1]; ++k) {
      if (!live[k]) continue;
      F += pair_F_[k];
      T += pair_Ti_[k];
    }
    for (std::uint32_t q = nl_.as_second.first[p]; q < nl_.as_second.first[p + 1]; ++q) {
      const std::uint32_t k = nl_.as_second.items[q];
      if (!live[k]) continue;
      F -= pair_F_[k];
      T += pair_Tj_[k];
    }
    // bonds as first grain, then as second grain: the fixed slots first (bond_gather_slots_),
    // then what the slots did not hold
    const std::uint32_t* slot = slots ? bond_gather_slots_.data() + 2 * K * p : nullptr;
    if (slots)
      for (std::uint32_t s = 0; s < System::kGatherSlots; ++s) {
        F += bond_F_[slot[s]];
        T += bond_Ti_[slot[s]];
      }
    for (std::uint32_t q = bond_first_.first[p] + K; q < bond_first_.first[p + 1]; ++q) {
      const std::uint32_t b = bond_first_.items[q];
      F += bond_F_[b];
      T += bond_Ti_[b];
    }
    if (slots)
      for (std::uint32_t s = 0; s < System::kGatherSlots; ++s) {
        F -= bond_F_[slot[K + s]];
        T += bond_Tj_[slot[K + s]];
      }
    for (std::uint32_t q = bond_second_.first[p] + K; q < bond_second_.first[p + 1]; ++q) {
      const std::uint32_t b = bond_second_.items[q];
      F -= bond_F_[b];
      T += bond_Tj_[b];
    }
    for (std::uint32_t q = wall_slots_.first[p]; q < wall_slots_.first[p + 1]; ++q) {
      const std::uint32_t k = wall_slots_.items[q];
      if (!wlive[k]) continue;
      F += wall_F_[k];
      T += wall_T_[k];
    }
    if (!rot) T.setZero();
    if (kDamp) {
      const Vec3& v = vel[p];
      const Vec3& wv = spin[p];
      for (int c = 0; c < 3; ++c) {
        const double f = F[c];
        const double df = a * std::fabs(f) * (v[c] > 0.0 ? 1.0 : (v[c] < 0.0 ? -1.0 : 0.0));
        F[c] = f - df;
        s.damping += df * v[c] * dt;
        const double tq = T[c];
        const double dtq = a * std::fabs(tq) * (wv[c] > 0.0 ? 1.0 : (wv[c] < 0.0 ? -1.0 : 0.0));
        T[c] = tq - dtq;
        s.damping += dtq * wv[c] * dt;
      }
    }
    force[p] = F;
    torque[p] = T;
    if (kKick) {
      vel[p] += h * inv_m[p] * F;
      if (rot) spin[p] += h * inv_I[p] * T;
      const double v2 = vel[p].squaredNorm();
      const Vec3& x = pos[p];
      // a NaN or inf in any of them makes the probe NaN or inf (0 * inf is NaN), tested once per
      // chunk below: three tests a grain cost the unbonded step 3-6 %, the bonded 0-2 %, measured
      // in-process (benchmarks/README.md, session 24)
      probe += v2 + spin[p].squaredNorm() + 0.0 * (x[0] + x[1] + x[2]);
      if (v2 > s.vmax2) s.vmax2 = v2;
    }
  }
  // (finite values overflow the probe only past 1e150 m/s or rad/s; check_health_ then finds
  // every grain finite and goes on to its speed test)
  if (kKick && !std::isfinite(probe)) ++s.bad;
  sums = s;
}

System::GatherSums System::compute_forces_(bool kick, double h, bool drift_next) {
  if (pair_law_.kind == ContactLawKind::Hertz) {
    pair_forces_<ContactLawKind::Hertz>();
    bond_forces_<ContactLawKind::Hertz>();
  } else {
    pair_forces_<ContactLawKind::Ice>();
    bond_forces_<ContactLawKind::Ice>();
  }
  if (cfg_.physics.bond_formation && dt_ > 0.0) form_bonds_();
  return walls_and_gather_(kick, h, kick && drift_next);
}

// Lasting contacts (flagged by the pair kernel) sinter into bonds. The new bond starts with
// the elastic strains that carry the contact's force, so the force is continuous; its neck
// radius follows the sintering law for the contact's age (at least the contact radius).
void System::form_bonds_() {
  const std::size_t np = nl_.size();
  const double T = cfg_.temperature;
  const double E = bond_law_.E, G = bond_law_.G;
  std::size_t added = 0;
  for (std::size_t k = 0; k < np; ++k) {
    ContactHistory& h = nl_.hist[k];
    if (!(h.flags & ContactHistory::kFormBond) || (h.flags & ContactHistory::kBonded)) continue;
    h.flags &= ~ContactHistory::kFormBond;
    h.flags |= ContactHistory::kBonded;
    const std::uint32_t i = nl_.pi[k], j = nl_.pj[k];
    const Vec3 dx = st_.pos[j] - st_.pos[i];
    const double dist = dx.norm();
    const Vec3 n = dx / dist;
    const double ri = st_.radius[i], rj = st_.radius[j];
    Bond b;
    b.i = i;
    b.j = j;
    b.set_length(dist);
    b.set_lever(ri, rj);
    b.cap_radius = std::min(ri, rj);
    const double d_eff = std::max(0.0, ri + rj - dist - h.offset);
    double rb = std::sqrt(ri * rj / (ri + rj) * d_eff);
    rb = std::max(rb, b.cap_radius * neck_ratio(cfg_.ice, h.age, T));
    rb = std::max(rb, b.cap_radius * cfg_.bond_formation_radius_ratio);
    rb = std::min(rb, cfg_.max_bond_radius_ratio * b.cap_radius);
    b.radius = rb;
    const double A = bond_area(rb);
    const Vec3& F = pair_F_[k];  // force on i carried by the contact
    const double sn = F.dot(n) / A;
    b.eps_n = sn / E;
    b.vp_n = -b.eps_n;  // geometric strain is zero at L = dist: all of it elastic
    b.gam_s = (F - F.dot(n) * n) / (A * G);
    b.strength_factor = cfg_.bond_formation_strength_factor;
    bonds_.push_back(b);
    BondHistory hb;
    hb.formed_at = physical_time_;
    bond_history_.push_back(hb);
    ++added;
  }
  if (added > 0) {
    bonds_formed_ += static_cast<long>(added);
    rebuild_bond_topology_();
    refresh_stability_();
  }
}

double System::stored_contacts() const {
  double e = 0.0;
  for (std::size_t k = 0; k < nl_.size(); ++k) {
    const ContactHistory& h = nl_.hist[k];
    if (!(h.flags & ContactHistory::kTouching) || (h.flags & ContactHistory::kBonded)) continue;
    const std::uint32_t i = nl_.pi[k], j = nl_.pj[k];
    ContactKinematics kin;
    const Vec3 dx = st_.pos[j] - st_.pos[i];
    const double dist = dx.norm();
    kin.overlap = st_.radius[i] + st_.radius[j] - dist;
    kin.n = dx / dist;
    kin.R_eff = st_.radius[i] * st_.radius[j] / (st_.radius[i] + st_.radius[j]);
    kin.m_eff = st_.mass[i] * st_.mass[j] / (st_.mass[i] + st_.mass[j]);
    e += contact_stored_energy(pair_law_, kin, h);
  }
  for (const Wall& w : walls_) {
    for (std::uint32_t i : w.candidates) {
      const ContactHistory& h = w.hist[i];
      if (!(h.flags & ContactHistory::kTouching)) continue;
      ContactKinematics kin;
      double lever;
      wall_geometry(w, st_.pos[i], st_.radius[i], kin.overlap, kin.n, lever);
      kin.R_eff = st_.radius[i];
      kin.m_eff = st_.mass[i];
      e += contact_stored_energy(w.law, kin, h);
    }
  }
  for (std::size_t k = 0; k < bonds_.size(); ++k) {
    const ContactHistory& h = bond_history_[k].contact;
    if (bonds_.intact(k) || !(h.flags & ContactHistory::kTouching)) continue;
    const Bond b = bonds_.get(k);
    ContactKinematics kin;
    const Vec3 dx = st_.pos[b.j] - st_.pos[b.i];
    const double dist = dx.norm();
    kin.overlap = st_.radius[b.i] + st_.radius[b.j] - dist;
    kin.n = dx / dist;
    kin.R_eff = st_.radius[b.i] * st_.radius[b.j] / (st_.radius[b.i] + st_.radius[b.j]);
    kin.m_eff = st_.mass[b.i] * st_.mass[b.j] / (st_.mass[b.i] + st_.mass[b.j]);
    e += contact_stored_energy(pair_law_, kin, h);
  }
  return e;
}

}  // namespace snowdem

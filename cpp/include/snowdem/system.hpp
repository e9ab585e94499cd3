// The running simulation: owns the particle state, the contact list, the bonds, the walls and
// the physics switches, and advances time with velocity Verlet.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "snowdem/bond.hpp"
#include "snowdem/bond_simd.hpp"
#include "snowdem/bond_tiles.hpp"
#include "snowdem/chunks.hpp"
#include "snowdem/contact.hpp"
#include "snowdem/ice.hpp"
#include "snowdem/neighbors.hpp"
#include "snowdem/sample.hpp"
#include "snowdem/state.hpp"
#include "snowdem/walls.hpp"

namespace snowdem {

// A run that went numerically wrong (NaN, runaway speeds, energy from nowhere).
class NumericalInstability : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Switches that let a run model no more than its scene needs; recorded in every result.
struct Physics {
  bool creep = true;             // viscoplastic bond strain (eqs. 2-3, 12)
  bool sintering_growth = true;  // neck growth by pressure sintering (eq. 16)
  bool bond_formation = false;   // lasting contacts sinter new bonds
  bool bond_aging = false;       // necks grow with time by sintering (neck_ratio law)
  bool pressure_melting = true;  // melting-point depression feeds creep and friction
  bool rotation = true;          // grain rotation, bond torsion and bending
  bool fracture = true;          // bonds break at the strength of ice
};

// Most OpenMP threads a System may ask for (more than that cannot help and may not be creatable).
constexpr int kMaxThreads = 256;
// Largest creep_interval: a bound chosen far above any useful N (the gain levels off by N = 8-16,
// benchmarks/README.md); the accuracy limit itself is checked at run time (max_creep_step).
constexpr long kMaxCreepInterval = 1000;
// Multi-rate creep is judged accurate while (N - 1) x per step stays below this (the stresses then
// lie within 0.2 (N - 1) x = 2e-4 of the largest per-step one: docs/numerics.md, "Multi-rate
// creep"; Python: timescale.CREEP_INTERVAL_LIMIT). The automatic interval aims at half of it, so
// that loads rising within one interval stay inside.
constexpr double kCreepSplitLimit = 1e-3;
constexpr double kAutoCreepSplitTarget = 0.5 * kCreepSplitLimit;
// Largest time scale S: beyond it a step spans more physical time than any rate law resolves.
constexpr double kMaxTimeScale = 1e12;

struct SystemConfig {
  std::string contact_law = "ice";  // "ice" (paper eqs. 8-9) or "hertz" (Hertz-Mindlin)
  double temperature = 263.15;      // K
  Vec3 gravity = Vec3(0, 0, -9.81);
  double dt = 0.0;                  // s; 0 = timestep_fraction * critical_timestep()
  double timestep_fraction = 0.2;
  bool allow_unstable_timestep = false;
  double skin = -1.0;               // m; < 0 = 0.1 * mean radius
  double time_scale = 1.0;          // S >= 1: loading and dynamics S times faster than physical
  double local_damping = 0.0;       // Cundall non-viscous damping coefficient, 0..1
  // grain material (0 / negative = from the ice laws at the run temperature)
  double youngs_modulus = 0.0;
  double poisson_ratio = -1.0;
  double density = kIceDensity;
  double friction = 0.2;            // Hertz law; ice law when ice_friction_law is false
  double restitution = 1.0;         // Hertz law
  // ice collision law options
  double indentation_time = 1.0;    // s, loading time at which the hardness (eq. 4) is taken
  // k_t / k_l of the ice law. Eq. 9 as printed is purely viscous (ratio 0), which gives no
  // static friction: a packing at rest then slides under any shear load, however small. The
  // default -1 adds a tangential spring with Mindlin's ratio 2 (1 - nu) / (2 - nu).
  double tangential_spring_ratio = -1.0;
  double tangential_damping_ratio = 1.0;
  bool ice_friction_law = true;
  double restitution_reference_velocity = 1.0;  // m/s, impact speed used for critical dt
  // bonds
  std::string creep_integrator = "exact";  // "exact", "implicit" or "explicit"
  // Multi-rate creep: the bonds' creep (with the pressure melting that feeds it and the neck
  // growth it drives) is updated every creep_interval steps, over the physical time since its
  // last update; elasticity, forces and fracture every step. 1 (default) = every step. Needs the
  // exact update of the power law, which over N steps at a fixed strain equals N single steps
  // (docs/numerics.md, "Multi-rate creep").
  long creep_interval = 1;
  // The interval chosen by the run (creep_interval is then its upper bound): after each creep
  // update the next one spans the most steps that keep (N - 1) x within kAutoCreepSplitTarget,
  // x per step taken from this update's largest, and at most twice the last interval.
  bool creep_interval_auto = false;
  double tensile_strength = 1.1e6;
  double compressive_strength = 10.0e6;
  double max_bond_radius_ratio = 1.0;
  double bond_damping_ratio = 0.0;      // bond dashpots, fraction of critical (0 = none)
  // "nominal" (default): principal stresses of the neck's mean normal and shear stresses -- the
  // 1.1 MPa of Bahaloo et al. 2022 is such a nominal strength (sigma_UTS / K_t, the neck's stress
  // concentration already in it). "peripheral": at the most loaded point of the neck's edge by
  // beam theory (normal + bending, shear + torsion), against the same strength.
  std::string fracture_criterion = "nominal";
  double bond_formation_time = 1.0;     // s of physical contact before a new bond forms
  double bond_formation_radius_ratio = 0.0;  // minimum neck/grain ratio of a new bond (0: law)
  double bond_formation_strength_factor = 1.0;  // new bonds' strength relative to the ice
  // Fraction of a neck's compressive creep shortening that drives its growth by pressure
  // sintering (eq. 16): 1 (default) takes all of it, so growth carries the neck creep factor F
  // of IceParams; 1 / F grows necks with the bulk-ice creep. An exploration knob
  // (docs/physics.md, "What F does to neck growth"), not a calibrated constant.
  double sintering_growth_factor = 1.0;
  // safety
  double max_initial_overlap = 0.1;     // of the smaller radius, for unbonded touching pairs
  // Initial overlaps of unbonded grains are permanent (plastic) flattening: contacts start
  // at zero force there (a prepared sample is stress free at the start of a test).
  bool initial_overlap_plastic = false;
  double max_speed = 100.0;             // m/s (simulation velocity) counted as a blow-up: no grain
                                        // of a snow test legitimately moves this fast
  long energy_check_interval = 2000;    // steps
  int threads = 0;                      // 0 = automatic (auto_threads of parallel.hpp: by the grains)
  // Integrate the grains' orientation quaternions. They are output only -- no force on a sphere
  // depends on them -- so a run that never reads them (compression_test, the peer benchmark)
  // skips their update, 4-5 % of a bonded step; orientations then raise instead of lying.
  bool track_orientations = true;
  IceParams ice;
  Physics physics;
};

struct EnergyLedger {
  double friction = 0.0, plastic = 0.0, contact_damping = 0.0, global_damping = 0.0;
  double creep = 0.0, fracture = 0.0, wall_work = 0.0, external_work = 0.0;
  double dissipated() const {
    return friction + plastic + contact_damping + global_damping + creep + fracture;
  }
};

struct BondCounts {
  long intact = 0, broken = 0, formed = 0, healed = 0;
};

class System {
 public:
  System(const Sample& sample, const SystemConfig& config);

  // --- walls ---
  int add_plane(const Vec3& point, const Vec3& normal, const Vec3& velocity,
                const WallMaterial& mat, const std::string& name);
  int add_cylinder(const Vec3& point, const Vec3& axis, double radius, const WallMaterial& mat,
                   const std::string& name);
  Wall& wall(int k);
  const Wall& wall(int k) const;
  int wall_count() const { return static_cast<int>(walls_.size()); }
  void set_wall_velocity(int k, const Vec3& v);
  // Undo the last add_plane / add_cylinder (a Loader whose later walls are refused).
  void remove_last_wall();

  // --- time stepping ---
  // The applied loads (state().ext_force, ext_torque) are written between calls, never during
  // one (the Python views, checkpoints): run() looks once per call whether any is set, and
  // steps without them skip both arrays (x1.05-1.09 of the bonded step, benchmarks/README.md
  // session 17). A caller that steps in its own loop (Loader) calls note_external_loads() once
  // before the loop and step_with_noted_loads() in it.
  //
  // drift_next: the caller will step again before it looks at the state or changes it, so
  // this step's gather may also do the next step's first half kick and drift, chunk by chunk
  // while the grains are in cache (the same operations in the same order: bit-identical).
  // Until that next step the grains' positions and velocities are half a step ahead
  // (drifted_ahead()); run() and the Loader pass true for every step but their last.
  void run(long steps);
  void note_external_loads();
  void step_with_noted_loads(bool drift_next = false);
  bool drifted_ahead() const { return drifted_ahead_; }
  double critical_timestep() const { return dt_crit_; }
  const std::string& critical_mode() const { return dt_crit_mode_; }
  double dt() const { return dt_; }
  void set_dt(double dt, bool allow_unstable);       // internal: keeps the automatic mode
  void set_user_dt(double dt, bool allow_unstable);  // a step the user fixes
  double time() const { return time_; }                       // simulation time (s)
  double physical_time() const { return physical_time_; }     // time seen by rate laws (s)
  long step_count() const { return step_; }
  double time_scale() const { return time_scale_; }
  void set_time_scale(double S);
  double local_damping() const { return cfg_.local_damping; }
  void set_local_damping(double a);
  const Vec3& gravity() const { return cfg_.gravity; }
  void set_gravity(const Vec3& g);

  // --- state ---
  ParticleState& state() { return st_; }
  const ParticleState& state() const { return st_; }
  // The bonds by slot: the order the kernels run them in, which compaction changes (intact bonds
  // first, broken ones last: bond_order.cpp). bond_id(k) is the lasting index of the bond in slot
  // k: its place in the sample's bond list, or after them in the order bonds formed.
  const BondTiles& bonds() const { return bonds_; }
  const std::vector<BondHistory>& bond_history() const { return bond_history_; }
  std::uint32_t bond_id(std::size_t k) const { return bond_id_[k]; }
  // how often the bonds were compacted (a diagnostic), and the slots of the broken bonds the
  // last compaction put last, which the vectorised kernel skips
  long bond_compactions() const { return bond_compactions_; }
  std::size_t broken_tail_begin() const { return broken_tail_begin_; }
  std::size_t broken_tail_end() const { return broken_tail_end_; }
  const NeighborList& neighbors() const { return nl_; }
  const SystemConfig& config() const { return cfg_; }
  const Physics& physics() const { return cfg_.physics; }
  // Switch physics during a run (e.g. stop forming bonds after a deposition); recorded by the
  // caller. Changing creep, rotation or growth re-resolves the bond law and the time step.
  void set_physics(const Physics& p);
  const ContactLawParams& contact_params() const { return pair_law_; }
  const BondLawParams& bond_params() const { return bond_law_; }
  BondCounts bond_counts() const;
  // A fixed grain keeps the velocities it is given (kinematic boundary grain).
  void set_fixed(std::size_t i, bool fixed);
  long contact_count() const;  // touching grain pairs (unbonded or broken bonds)

  // --- energy (J) ---
  double kinetic_translational() const;
  double kinetic_rotational() const;
  double gravitational() const;   // -sum m g.x (zero level at the origin)
  double stored_contacts() const;
  double stored_bonds() const;
  const EnergyLedger& ledger() const { return ledger_; }

  // Bond stress state (Pa) recomputed from the stored elastic strains of the bond in slot b.
  void bond_stresses(std::size_t b, double& sigma_n, double& tau_s, double& tau_t,
                     double& sigma_b) const;

  long timestep_reductions() const { return dt_reductions_; }
  // Which kernel updates the intact bonds: "avx512", "avx2", "sse2" (vectorised, bit-identical
  // to the scalar one) or "scalar" (laws the vectorised kernel does not cover, other CPUs).
  const char* bond_kernel() const;
  // how the gather reads each grain's bond rows: "slots" (fixed slots) or "lists" (loops)
  const char* bond_gather() const { return gather_slots_ ? "slots" : "lists"; }
  using BondKernelFn = simd::BondKernelSums (*)(const simd::BondKernelArgs&, std::size_t, std::size_t);
  // The largest creep step x = 2 M C t s_tr^2 (exact power law, n = 3; t the physical time a creep
  // update spans: creep_interval steps) of any intact bond's component in any creep update since
  // construction or reset_max_creep_step() (NaN for other creep laws): what the accuracy of
  // multi-rate creep depends on (docs/numerics.md).
  double max_creep_step() const;
  // The largest (n - 1) x / n of any creep update since construction or reset_max_creep_step(),
  // n the steps it spanned: (N - 1) x per step, which multi-rate creep's accuracy is judged by
  // (kCreepSplitLimit; 0 with creep every step; NaN for other creep laws).
  double max_creep_split() const;
  void reset_max_creep_step() { creep_x_max_ = 0.0; creep_split_max_ = 0.0; }
  // Steps the next creep update spans: creep_interval, or the run's choice with creep_interval_auto.
  long current_creep_interval() const { return cfg_.creep_interval_auto ? creep_interval_now_ : cfg_.creep_interval; }
  int threads() const { return nthreads_; }
  // Bytes held by the state and the interaction lists (capacities of the arrays).
  std::size_t memory_bytes() const;
  // Checkpoints: the full dynamic state as bytes, and its restoration (same sample, config
  // and walls; see checkpoint.cpp).
  std::string save_state() const;
  void load_state(const std::string& data);

  void rebuild_neighbors();
  void invalidate_forces() {
    forces_valid_ = false;
    drifted_ahead_ = false;  // the state was written from outside: the next step drifts it itself
  }
  std::size_t neighbor_builds() const { return nl_.builds; }

 private:
  void load_state_(const std::string& data);
  void resolve_materials_();
  void attach_wall_(Wall& w);
  void compute_critical_timestep_();
  void rebuild_bond_topology_();
  bool bonds_need_compaction_() const;
  void compact_bonds_();
  void select_bond_kernel_();
  BondKernelFn active_bond_kernel_() const;
  bool needs_rebuild_(double max_displacement) const;  // since the last neighbour build
  // What the gather sums besides the forces: Cundall damping work and, with the second half
  // kick (step), the largest squared speed after it and the grains with a non-finite position,
  // velocity or spin. One thread's share, or all threads' combined in thread order.
  struct GatherSums {
    double damping = 0.0, vmax2 = 0.0;
    int bad = 0;
  };
  // kick: also the second half kick over h (half a time step), in the gather's pass;
  // drift_next: then also the next step's first half kick and drift (drift_chunk_)
  GatherSums compute_forces_(bool kick = false, double h = 0.0, bool drift_next = false);
  void evaluate_forces_();
  template <ContactLawKind L> void pair_forces_();
  template <ContactLawKind L> void bond_forces_();
  template <ContactLawKind L> void wall_forces_(Wall& w, Dissipation* dis);
  GatherSums walls_and_gather_(bool kick, double h, bool drift_next);
  template <bool kDamp, bool kKick, bool kExternal>
  void gather_grains_(double h, std::size_t begin, std::size_t end, GatherSums& sums);
  template <bool kExternal>
  void gather_grains_choose_(bool damp, bool kick, double h, std::size_t begin, std::size_t end, GatherSums& sums) {
    if (damp && kick) gather_grains_<true, true, kExternal>(h, begin, end, sums);
    else if (damp) gather_grains_<true, false, kExternal>(h, begin, end, sums);
    else if (kick) gather_grains_<false, true, kExternal>(h, begin, end, sums);
    else gather_grains_<false, false, kExternal>(h, begin, end, sums);
  }
  void index_wall_slots_();
  void reset_pair_slots_();
  void clear_pair_slots_(std::size_t k);
  void form_bonds_();
  bool neck_growth_on_() const;
  void refresh_stability_();
  void check_health_(double vmax2, bool finite);
  void check_energy_();
  [[noreturn]] void blow_up_(const std::string& what) const;
  double total_energy_balance_() const;

  SystemConfig cfg_;
  ParticleState st_;
  NeighborList nl_;
  BondTiles bonds_;
  std::vector<BondHistory> bond_history_;  // bond_history_[k] belongs to bonds_[k]
  std::vector<std::uint32_t> bond_id_;     // bond_id_[k]: the lasting index of bonds_[k] (bond_id)
  // Slots [broken_tail_begin_, broken_tail_end_): the bonds that were broken at the last
  // compaction (a bond healed since may sit there too: the scalar code runs it). The vectorised
  // kernel skips them, so that broken bonds no longer take lanes from intact ones.
  std::size_t broken_tail_begin_ = 0, broken_tail_end_ = 0;
  long bond_compactions_ = 0;
  bool bond_compaction_ = true;  // off only for tests (environment SNOWDEM_BOND_COMPACTION=off)
  Csr bond_first_, bond_second_, bond_exclusion_;  // bond incidence and exclusion rows
  std::vector<Wall> walls_;
  ContactLawParams pair_law_;
  BondLawParams bond_law_;
  // per-interaction force buffers (deterministic gather, no atomics)
  std::vector<Vec3> pair_F_, pair_Ti_, pair_Tj_;
  std::vector<std::uint8_t> pair_live_;  // 1: the pair's slots hold a force (else zeros)
  // per bond: the force on i and the torques on i and j; two padding rows after the last bond
  // (index_bond_gather_slots_)
  std::vector<Vec3> bond_F_, bond_Ti_, bond_Tj_;
  // The gather's fixed slots: for grain p, 2 kGatherSlots bond indices from
  // bond_gather_slots_[2 kGatherSlots p] -- its first kGatherSlots bonds as first grain, then as
  // second grain, padded with rows that add nothing; a grain's further bonds come from the
  // incidence rows. A fixed number of rows per grain instead of loops whose trip counts change
  // from grain to grain (exits a branch predictor cannot know), with loads that do not wait on them.
  static constexpr std::uint32_t kGatherSlots = 3;
  std::vector<std::uint32_t> bond_gather_slots_;
  bool gather_slots_ = false;
  void index_bond_gather_slots_();
  // the walls' candidate grains' force and torque slots (all walls, wall after wall; Wall::slot_begin),
  // 1 where a slot holds a force, and each grain's slots in wall order (for the gather). Rebuilt
  // with the candidate lists (index_wall_slots_, when wall_slots_valid_ is false).
  std::vector<Vec3> wall_F_, wall_T_;
  std::vector<std::uint8_t> wall_live_;
  Csr wall_slots_;
  bool wall_slots_valid_ = false;
  // per chunk of a wall's candidates (kWallChunk), wall after wall (wall k's from wall_chunk_first_[k],
  // set with the slots by index_wall_slots_), combined in that order
  static constexpr std::size_t kWallChunk = 256;
  std::vector<Dissipation> wall_dissipation_;
  std::vector<std::size_t> wall_chunk_first_;
  std::vector<GatherSums> gather_sums_;        // per chunk of grains, combined in chunk order
  // the bond update's and the gather's chunks (chunks.hpp): fixed sizes, so that the sums are
  // grouped the same way for any thread count; for 20,000 grains (51,500 bonds) about 100 chunks
  // of bonds and 80 of grains, some 20-40 us of work each at one thread on this project's host
  // (from the profile's shares of a step). The sizes measured best of 256-2048 bonds with half as
  // many grains (benchmarks/README.md session 18).
  static constexpr std::size_t kBondChunk = 512, kGrainChunk = 256;
  static_assert(kBondChunk % simd::kBondTile == 0, "bond chunks are whole tiles");
  // the pairs' chunks likewise: 1,024 pairs, a few microseconds at one thread (most pairs of the
  // Verlet list do not touch and cost a few ns); not tuned
  static constexpr std::size_t kPairChunk = 1024;
  ChunkQueue bond_chunks_, grain_chunks_, pair_chunks_;
  std::vector<Dissipation> pair_dissipation_;  // per chunk of pairs, combined in chunk order
  // one chunk of bonds' sums (bond_forces_), per chunk of bonds, combined in chunk order
  struct BondAcc {
    double creep = 0.0, fracture = 0.0, damping = 0.0;
    double x_max = 0.0;  // largest creep step (bond_simd.hpp, BondKernelSums)
    long healed = 0;
    Dissipation contact;
  };
  std::vector<BondAcc> bond_chunk_acc_;
  // scratch of the vectorised bond kernel: failure mode per bond (or broken before the step)
  std::vector<std::uint8_t> bond_mode_;
  BondKernelFn bond_kernel_fn_ = nullptr;
  const char* bond_kernel_name_ = "scalar";
  double dt_ = 0.0, dt_crit_ = 0.0;
  std::string dt_crit_mode_;
  double time_ = 0.0, physical_time_ = 0.0, time_scale_ = 1.0;
  long step_ = 0;
  double creep_pending_ = 0.0;  // physical time the bonds' creep has not been updated for (creep_interval > 1)
  double creep_x_max_ = 0.0;    // see max_creep_step()
  double creep_split_max_ = 0.0;  // see max_creep_split()
  long creep_steps_pending_ = 0;  // steps gathered since the last creep update (creep_interval_auto)
  long creep_interval_now_ = 1;   // steps the next creep update spans (creep_interval_auto)
  // a contact of this step sinters into a bond at its end (set by pair_forces_, read by
  // bond_forces_ in the same force evaluation, so never stale and not checkpointed)
  bool bonds_forming_ = false;
  double skin_ = 0.0;
  int nthreads_ = 1;
  double mean_radius_ = 0.0;
  EnergyLedger ledger_;
  long bonds_formed_ = 0;
  long bonds_healed_ = 0;
  long dt_reductions_ = 0;
  // one chunk's results of the first half kick and drift, combined in chunk order
  struct StepPartial {
    double external_work = 0.0, max_coordinate = 0.0, max_displacement2 = 0.0;
    bool drifted = false;  // done (by the step, or ahead by the previous step's gather)
  };
  std::vector<StepPartial> step_partials_;  // per chunk of grains (grain_chunks_), combined in chunk order
  // The first half kick and drift of the grains [begin, end), with the orientations, into p.
  void drift_chunk_(double h, std::size_t begin, std::size_t end, StepPartial& p);
  template <bool kTrack, bool kRot, bool kLoads>
  void drift_grains_(double h, std::size_t begin, std::size_t end, StepPartial& p);
  template <bool kLoads>
  void drift_grains_choose_(bool track, bool rot, double h, std::size_t begin, std::size_t end, StepPartial& p) {
    if (track && rot) drift_grains_<true, true, kLoads>(h, begin, end, p);
    else if (track) drift_grains_<true, false, kLoads>(h, begin, end, p);
    else if (rot) drift_grains_<false, true, kLoads>(h, begin, end, p);
    else drift_grains_<false, false, kLoads>(h, begin, end, p);
  }
  // step_partials_ were filled by the previous step's gather (drift_next): this step's drift is
  // done for every chunk marked drifted
  bool drifted_ahead_ = false;
  double energy_ref_ = 0.0, energy_scale_ = 0.0;
  bool energy_ref_set_ = false;
  bool forces_valid_ = false;
  bool external_loads_ = true;  // any ext_force or ext_torque non-zero (note_external_loads)
  bool dt_auto_ = true;
};

}  // namespace snowdem

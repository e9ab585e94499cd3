// Verlet neighbour list built on a cell grid. Pairs (i < j) closer than r_i + r_j + skin are
// listed, sorted by (i, j); the list is rebuilt only when some grain (or wall) has moved more
// than half the skin since the last build, which makes the cost O(N) per rebuild and nothing
// in between. Tangential histories follow their pair across rebuilds (a linear merge of the
// sorted old and new lists).
#pragma once

#include <cstdint>
#include <vector>

#include "snowdem/contact.hpp"
#include "snowdem/vec.hpp"

namespace snowdem {

// Compressed sparse rows: rows[first[r] .. first[r+1]) for row r.
struct Csr {
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> items;
  std::uint32_t begin(std::size_t r) const { return first[r]; }
  std::uint32_t end(std::size_t r) const { return first[r + 1]; }
};

struct NeighborList {
  std::vector<std::uint32_t> pi, pj;     // pair grains, sorted by (pi, pj), pi < pj
  std::vector<std::uint32_t> first;      // pairs of grain i: [first[i], first[i+1])
  Csr as_second;                         // pairs in which grain p is pj (for the gather)
  std::vector<ContactHistory> hist;      // one per pair, follows the pair across rebuilds
  std::vector<Vec3> ref_pos;             // grain positions at the last build
  std::size_t builds = 0;

  std::size_t size() const { return pi.size(); }

  // Rebuild from positions and radii. `excluded` lists, per grain, partners that must not be
  // listed (bonded pairs, handled by the bond kernel); rows sorted ascending.
  // `nthreads` > 0 caps the OpenMP team (the System's thread count); 0: all available.
  void build(const std::vector<Vec3>& pos, const std::vector<double>& radius, double skin,
             const Csr& excluded, int nthreads = 0);
};

}  // namespace snowdem

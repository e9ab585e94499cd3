// Cell-grid construction of the Verlet pair list, and the history-preserving merge.
#include "snowdem/neighbors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "snowdem/parallel.hpp"

namespace snowdem {

namespace {
inline bool contains_sorted(const Csr& c, std::uint32_t row, std::uint32_t value) {
  if (c.first.empty()) return false;
  for (std::uint32_t k = c.first[row]; k < c.first[row + 1]; ++k) {
    if (c.items[k] == value) return true;
    if (c.items[k] > value) return false;
  }
  return false;
}
}  // namespace

void NeighborList::build(const std::vector<Vec3>& pos, const std::vector<double>& radius,
                         double skin, const Csr& excluded, int nthreads) {
  const std::size_t n = pos.size();
  std::vector<std::uint32_t> new_pi, new_pj;
  std::vector<std::uint32_t> new_first(n + 1, 0);
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("too many grains for 32-bit indices");

  if (n > 0) {
    Vec3 lo = pos[0], hi = pos[0];
    double rmax = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      lo = lo.cwiseMin(pos[i]);
      hi = hi.cwiseMax(pos[i]);
      rmax = std::max(rmax, radius[i]);
    }
    // Cell edge: the longest possible listed distance, enlarged if the grid would be too
    // big (keeps memory O(N) even when grains spread out).
    double h = 2.0 * rmax + skin;
    const Vec3 ext = (hi - lo).cwiseMax(Vec3::Constant(h));
    const double max_cells = std::max<double>(8.0 * n, 64.0);
    while ((std::floor(ext.x() / h) + 1) * (std::floor(ext.y() / h) + 1) *
               (std::floor(ext.z() / h) + 1) > max_cells)
      h *= 1.26;
    const long nx = static_cast<long>(std::floor(ext.x() / h)) + 1;
    const long ny = static_cast<long>(std::floor(ext.y() / h)) + 1;
    const long nz = static_cast<long>(std::floor(ext.z() / h)) + 1;
    const std::size_t ncell = static_cast<std::size_t>(nx * ny * nz);
    std::vector<std::uint32_t> cell_of(n);
    std::vector<std::uint32_t> cell_start(ncell + 1, 0);
    auto cell_coord = [&](const Vec3& p, long& cx, long& cy, long& cz) {
      cx = std::min(nx - 1, std::max(0L, static_cast<long>((p.x() - lo.x()) / h)));
      cy = std::min(ny - 1, std::max(0L, static_cast<long>((p.y() - lo.y()) / h)));
      cz = std::min(nz - 1, std::max(0L, static_cast<long>((p.z() - lo.z()) / h)));
    };
    for (std::size_t i = 0; i < n; ++i) {
      long cx, cy, cz;
      cell_coord(pos[i], cx, cy, cz);
      cell_of[i] = static_cast<std::uint32_t>((cz * ny + cy) * nx + cx);
      ++cell_start[cell_of[i] + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
    std::vector<std::uint32_t> cell_items(n);
    {
      std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
      for (std::size_t i = 0; i < n; ++i) cell_items[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
    }

    // Per-grain partner lists, built in parallel, then concatenated in grain order.
    std::vector<std::uint32_t> count(n, 0);
    const int team = nthreads > 0 ? nthreads : max_threads();
    std::vector<std::vector<std::uint32_t>> tl_j(team);
#pragma omp parallel num_threads(team)
    {
      const int t = thread_id();
      std::vector<std::uint32_t>& buf = tl_j[t];
      std::vector<std::uint32_t> row;
      // static schedule: thread t owns a contiguous block of grains, so concatenating the
      // thread buffers in thread order gives pairs sorted by i.
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        long cx, cy, cz;
        cell_coord(pos[i], cx, cy, cz);
        row.clear();
        for (long dz = -1; dz <= 1; ++dz) {
          const long z = cz + dz;
          if (z < 0 || z >= nz) continue;
          for (long dy = -1; dy <= 1; ++dy) {
            const long y = cy + dy;
            if (y < 0 || y >= ny) continue;
            for (long dx = -1; dx <= 1; ++dx) {
              const long x = cx + dx;
              if (x < 0 || x >= nx) continue;
              const std::size_t c = static_cast<std::size_t>((z * ny + y) * nx + x);
              for (std::uint32_t k = cell_start[c]; k < cell_start[c + 1]; ++k) {
                const std::uint32_t j = cell_items[k];
                if (j <= i) continue;
                const double cut = radius[i] + radius[j] + skin;
                if ((pos[j] - pos[i]).squaredNorm() < cut * cut &&
                    !contains_sorted(excluded, static_cast<std::uint32_t>(i), j))
                  row.push_back(j);
              }
            }
          }
        }
        std::sort(row.begin(), row.end());
        count[i] = static_cast<std::uint32_t>(row.size());
        buf.insert(buf.end(), row.begin(), row.end());
      }
    }
    for (std::size_t i = 0; i < n; ++i) new_first[i + 1] = new_first[i] + count[i];
    new_pj.reserve(new_first[n]);
    for (auto& b : tl_j) new_pj.insert(new_pj.end(), b.begin(), b.end());
    new_pi.resize(new_pj.size());
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = new_first[i]; k < new_first[i + 1]; ++k) new_pi[k] = static_cast<std::uint32_t>(i);
  }

  // Carry histories over: both lists are sorted by (i, j).
  std::vector<ContactHistory> new_hist(new_pj.size());
  if (!hist.empty() && first.size() == n + 1) {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t a = first[i], ae = first[i + 1];
      for (std::uint32_t b = new_first[i]; b < new_first[i + 1]; ++b) {
        while (a < ae && pj[a] < new_pj[b]) ++a;
        if (a < ae && pj[a] == new_pj[b]) new_hist[b] = hist[a];
      }
    }
  }

  // Reverse index: for each grain p, the pairs where it is the second grain, ascending.
  Csr second;
  second.first.assign(n + 1, 0);
  for (std::uint32_t j : new_pj) ++second.first[j + 1];
  for (std::size_t p = 0; p < n; ++p) second.first[p + 1] += second.first[p];
  second.items.resize(new_pj.size());
  {
    std::vector<std::uint32_t> fill(second.first.begin(), second.first.end() - 1);
    for (std::size_t k = 0; k < new_pj.size(); ++k) second.items[fill[new_pj[k]]++] = static_cast<std::uint32_t>(k);
  }

  pi.swap(new_pi);
  pj.swap(new_pj);
  first.swap(new_first);
  hist.swap(new_hist);
  as_second = std::move(second);
  ref_pos = pos;
  ++builds;
}

}  // namespace snowdem

// Work in fixed chunks, balanced between threads as they go, with results that do not depend on
// which thread ran what (issue 8, benchmarks/README.md session 18).
//
// The items [0, n) fall into chunks of a fixed size. Each thread starts on its own contiguous
// run of chunks (the static split, so that it keeps to its part of the arrays) from the front;
// a thread done with its run takes chunks from the back of the others' runs. On a shared host
// one of two vCPUs is often held up for a few hundred microseconds inside a parallel region;
// with a static split its partner then waits at the region's end (a mean of 160-410 us per
// region here). A caller puts each chunk's sums in the chunk's own slot and adds them in chunk
// order, so those sums are the same to the bit for any thread count and any interleaving.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace snowdem {

class ChunkQueue {
 public:
  // Serial, before the parallel region: n items in chunks of `chunk`, split among `threads`.
  void reset(std::size_t n, std::size_t chunk, int threads) {
    n_ = n;
    chunk_ = chunk;
    count_ = n == 0 ? 0 : (n - 1) / chunk + 1;
    if (threads > capacity_) {
      runs_.reset(new Run[threads]);
      capacity_ = threads;
    }
    threads_ = threads;
    const std::size_t T = static_cast<std::size_t>(threads);
    for (std::size_t t = 0; t < T; ++t) {
      const std::uint64_t front = count_ * t / T, back = count_ * (t + 1) / T;
      runs_[t].v.store(front | back << 32, std::memory_order_relaxed);
    }
  }
  std::size_t chunks() const { return count_; }

  // Inside the region: thread t's next chunk (its index and items [begin, end)), false when
  // every chunk has been taken.
  bool next(int t, std::size_t& index, std::size_t& begin, std::size_t& end) {
    bool got = take(t, true, index);
    for (int d = 1; !got && d < threads_; ++d) got = take((t + d) % threads_, false, index);
    if (!got) return false;
    range(index, begin, end);
    return true;
  }

  // The items [begin, end) of chunk `index`.
  void range(std::size_t index, std::size_t& begin, std::size_t& end) const {
    begin = index * chunk_;
    end = begin + chunk_ < n_ ? begin + chunk_ : n_;
  }

 private:
  // a run's chunks [front, back) as one word, so that its owner (from the front) and a thief
  // (from the back) never take the same chunk
  struct alignas(64) Run {
    std::atomic<std::uint64_t> v{0};
  };
  bool take(int run, bool from_front, std::size_t& index) {
    std::atomic<std::uint64_t>& v = runs_[run].v;
    std::uint64_t old = v.load(std::memory_order_relaxed);
    for (;;) {
      const std::uint64_t front = old & 0xffffffffu, back = old >> 32;
      if (front >= back) return false;
      const std::uint64_t now = from_front ? (front + 1) | back << 32 : front | (back - 1) << 32;
      if (v.compare_exchange_weak(old, now, std::memory_order_acq_rel, std::memory_order_relaxed)) {
        index = static_cast<std::size_t>(from_front ? front : back - 1);
        return true;
      }
    }
  }

  std::unique_ptr<Run[]> runs_;
  int capacity_ = 0, threads_ = 0;
  std::size_t n_ = 0, chunk_ = 1, count_ = 0;
};

}  // namespace snowdem

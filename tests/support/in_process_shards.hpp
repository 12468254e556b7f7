// R ranks simulated as R threads of one process: an allgather through shared slots and a
// std::barrier, so the per-sample reduction (losses/shard.hpp) can be tested without MPI.
#pragma once
#include <barrier>
#include <functional>
#include <span>
#include <thread>
#include <vector>

#include "losses/shard.hpp"

namespace cwm::test {

class InProcessExchange {
 public:
  explicit InProcessExchange(int ranks) : slots_(static_cast<size_t>(ranks)), barrier_(ranks) {}

  Shard shard(int rank) {
    Shard s;
    s.rank = rank, s.size = int(slots_.size());
    s.allgather = [this, rank](std::span<const double> mine) { return allgather(rank, mine); };
    return s;
  }

 private:
  std::vector<double> allgather(int rank, std::span<const double> mine) {
    slots_[size_t(rank)].assign(mine.begin(), mine.end());
    barrier_.arrive_and_wait();  // every rank has written its slot
    std::vector<double> all;
    for (const std::vector<double>& s : slots_) all.insert(all.end(), s.begin(), s.end());
    barrier_.arrive_and_wait();  // every rank has read every slot before any writes the next
    return all;
  }

  std::vector<std::vector<double>> slots_;
  std::barrier<> barrier_;
};

// Runs f(shard) on `ranks` threads, one shard each, and waits for all.
inline void run_on_shards(int ranks, const std::function<void(const Shard&)>& f) {
  InProcessExchange x(ranks);
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r) threads.emplace_back([&, r] { f(x.shard(r)); });
  for (std::thread& t : threads) t.join();
}

}  // namespace cwm::test

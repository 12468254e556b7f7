// The ranks of a run and the one collective the toolkit needs. Built with Open MPI
// (-DCWM_MPI=ON, communicator_mpi.cpp) the ranks are MPI_COMM_WORLD's; without it
// (communicator_single.cpp) there is exactly one rank, which is a correct communicator of
// size 1, not a stub: every function below has its meaning there too.
//
// Results must not depend on the rank count: work is split by item index (block_range), every
// item is seeded by its index, and the items' results are gathered in rank order, which is item
// order, so every rank ends up with the same bytes whatever R is.
//
// An MPI failure prints one line naming the call and MPI's message to stderr and ends every rank
// with a nonzero status (MPI_Abort): a collective cannot be left half-done on the other ranks.
#pragma once
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

namespace cwm::dist {

// MPI_Init_thread (MPI_THREAD_FUNNELED: only the main thread calls MPI; worker threads compute)
// on construction, MPI_Finalize on destruction. Started without mpirun it is an MPI singleton of
// one rank. A second Session while one exists does nothing. Without MPI both are no-ops.
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

 private:
  bool owns_ = false;  // this Session initialised MPI and so finalises it
};

// This process's rank and the number of ranks (0 and 1 before a Session or without MPI).
int rank();
int size();
inline bool is_root() { return rank() == 0; }

// Every rank's `mine` concatenated in rank order, on every rank (MPI_Allgatherv; the sizes are
// exchanged first, so ranks may contribute different lengths, zero included).
std::vector<double> allgather(std::span<const double> mine);
std::vector<std::byte> allgather_bytes(std::span<const std::byte> mine);

// [begin, end) of items 0..n-1 owned by `rank` of `size`: contiguous blocks in rank order, the
// first n % size of them one item longer. A cwm::InputError if size < 1 or rank is not in
// [0, size).
std::pair<std::size_t, std::size_t> block_range(std::size_t n, int rank, int size);

// Ends every rank with `exit_code` now (MPI_Abort; std::exit without MPI). For an error seen on
// one rank while the others may wait in a collective, where returning from main would hang them.
[[noreturn]] void abort_all(int exit_code);

}  // namespace cwm::dist

// The communicator of a build without MPI (-DCWM_MPI=OFF): one rank, rank 0, so every gather
// is the rank's own contribution.
#include <cstdlib>

#include "distributed/communicator.hpp"

namespace cwm::dist {

Session::Session(int&, char**&) {}
Session::~Session() = default;

int rank() { return 0; }
int size() { return 1; }

std::vector<double> allgather(std::span<const double> mine) { return {mine.begin(), mine.end()}; }
std::vector<std::byte> allgather_bytes(std::span<const std::byte> mine) { return {mine.begin(), mine.end()}; }

void abort_all(int exit_code) { std::exit(exit_code); }

}  // namespace cwm::dist

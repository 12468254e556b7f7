// The communicator of a build with Open MPI (-DCWM_MPI=ON): MPI_COMM_WORLD, through the C API.
#include <mpi.h>

#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <string>

#include "distributed/communicator.hpp"

namespace cwm::dist {
namespace {

bool initialised() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}

// One line naming the failed call and MPI's reason, then every rank ends: the others may be
// waiting in the same collective, so returning an error from this rank alone would hang them.
[[noreturn]] void fail(const char* call, int code) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  if (MPI_Error_string(code, text, &length) != MPI_SUCCESS) length = 0;
  std::cerr << "cwm: MPI error on rank " << rank() << ": " << call << " failed: " << std::string(text, length)
            << std::endl;
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();  // MPI_Abort does not return; this keeps [[noreturn]] honest if it did
}

void check(const char* call, int code) {
  if (code != MPI_SUCCESS) fail(call, code);
}

// Allgatherv of `mine` (elements of MPI type `type`) in rank order.
template <class T>
std::vector<T> gather_all(std::span<const T> mine, MPI_Datatype type) {
  if (!initialised()) return {mine.begin(), mine.end()};
  const int n = size();
  if (mine.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    fail("MPI_Allgatherv (a rank's part exceeds INT_MAX elements)", MPI_ERR_COUNT);
  const int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(n)), displs(static_cast<std::size_t>(n));
  check("MPI_Allgather", MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD));
  std::int64_t total = 0;
  for (int r = 0; r < n; ++r) {
    if (total > std::numeric_limits<int>::max())
      fail("MPI_Allgatherv (the gathered total exceeds INT_MAX elements)", MPI_ERR_COUNT);
    displs[static_cast<std::size_t>(r)] = static_cast<int>(total);
    total += counts[static_cast<std::size_t>(r)];
  }
  std::vector<T> all(static_cast<std::size_t>(total));
  // MPI reads the send buffer only; the C API of MPI 3 takes it as const void*.
  check("MPI_Allgatherv", MPI_Allgatherv(mine.data(), count, type, all.data(), counts.data(), displs.data(), type,
                                         MPI_COMM_WORLD));
  return all;
}

}  // namespace

Session::Session(int& argc, char**& argv) {
  int already = 0;
  MPI_Initialized(&already);
  if (already) return;
  int provided = 0;
  if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    std::cerr << "cwm: MPI error: MPI_Init_thread failed" << std::endl;
    std::exit(1);
  }
  owns_ = true;
  // Errors come back as codes, so check() can say which call failed in one line.
  check("MPI_Comm_set_errhandler", MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN));
  if (provided < MPI_THREAD_FUNNELED) fail("MPI_Init_thread (MPI_THREAD_FUNNELED is not provided)", MPI_ERR_OTHER);
}

Session::~Session() {
  if (owns_ && initialised()) MPI_Finalize();
}

int rank() {
  if (!initialised()) return 0;
  int r = 0;
  check("MPI_Comm_rank", MPI_Comm_rank(MPI_COMM_WORLD, &r));
  return r;
}

int size() {
  if (!initialised()) return 1;
  int n = 1;
  check("MPI_Comm_size", MPI_Comm_size(MPI_COMM_WORLD, &n));
  return n;
}

std::vector<double> allgather(std::span<const double> mine) { return gather_all(mine, MPI_DOUBLE); }
std::vector<std::byte> allgather_bytes(std::span<const std::byte> mine) { return gather_all(mine, MPI_BYTE); }

void abort_all(int exit_code) {
  if (initialised()) MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::exit(exit_code);
}

}  // namespace cwm::dist

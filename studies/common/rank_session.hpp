// A study's (or `cwm compare`'s) MPI session, the first line of its main: MPI is initialised for
// the run, and ranks other than 0 print nothing to stdout (it goes to /dev/null), so the output
// of R ranks is the output of one process. The sweeps distribute through distributed_for.hpp;
// OutputDir, render() and the generated-file writers publish on rank 0 only.
#pragma once
#include "distributed/communicator.hpp"

namespace cwm::study {

class RankSession {
 public:
  RankSession(int& argc, char**& argv);

 private:
  dist::Session mpi_;
};

}  // namespace cwm::study

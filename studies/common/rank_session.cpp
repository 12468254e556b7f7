#include "common/rank_session.hpp"

#include <cstdio>
#include <string>

#include "core/types.hpp"

namespace cwm::study {

RankSession::RankSession(int& argc, char**& argv) : mpi_(argc, argv) {
  if (!dist::is_root() && !std::freopen("/dev/null", "w", stdout))
    throw InputError("cannot redirect rank " + std::to_string(dist::rank()) + "'s stdout to /dev/null");
}

}  // namespace cwm::study

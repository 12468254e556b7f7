#include "model/rollout_finite.hpp"

#include <cmath>
#include <string>

namespace cwm {
namespace {

// `m` is [B, H * per_step] (per_step columns for each horizon step t).
void check(const Mat<double>& m, Index per_step, const char* name) {
  for (Index b = 0; b < m.rows(); ++b)
    for (Index j = 0; j < m.cols(); ++j)
      if (!std::isfinite(m(b, j)))
        throw NonFiniteRolloutError("rollout: the reference computation produced a non-finite " + std::string(name) +
                                    " (" + std::to_string(m(b, j)) + " at b=" + std::to_string(b) +
                                    ", t=" + std::to_string(j / per_step) + "); no output written");
}

}  // namespace

void require_finite_rollout(const RolloutOutput<double>& o) {
  const Index H = o.H > 0 ? o.H : 1;
  // Trajectory order: the state first, so the message names where the overflow started.
  check(o.z_trajectory, o.z_trajectory.cols() / H, "z_trajectory");
  check(o.momenta, o.momenta.cols() / H, "momenta");
  check(o.chart_logits, o.chart_logits.cols() / H, "chart_logits");
  check(o.phi_eff, 1, "phi_eff");
  check(o.hodge_conservative_ratio, 1, "hodge_conservative_ratio");
  check(o.hodge_solenoidal_ratio, 1, "hodge_solenoidal_ratio");
  check(o.hodge_harmonic_ratio, 1, "hodge_harmonic_ratio");
  check(o.hodge_harmonic_forces, o.hodge_harmonic_forces.cols() / H, "hodge_harmonic_forces");
  check(o.router_weights_final, o.router_weights_final.cols(), "router_weights_final");
  if (!std::isfinite(o.energy_var))
    throw NonFiniteRolloutError("rollout: the reference computation produced a non-finite energy_var (" +
                                std::to_string(o.energy_var) + "); no output written");
}

}  // namespace cwm

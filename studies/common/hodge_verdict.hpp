// Two verdicts on whether a world model's forces are "healthy" in the design's sense, so the
// hodge study can set them side by side per model (issue 14):
//   - the reference diagnostic's: the design's bands (design doc, "Hodge Ratios") applied to the
//     mean conservative and solenoidal ratios and the largest harmonic ratio of its rollouts;
//   - hodge_fit's: the same bands applied to the fractions of a real Helmholtz-Hodge
//     decomposition of the force head (integrators/fits/hodge_fit.hpp), with the conservativity
//     defect |force - grad Phi_eff| / |force| beside it.
// The model fit's settings live here because both studies run it: hodge_fit reports the fit,
// hodge recomputes its largest basis with the same points so the two studies quote one number.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "integrators/fits/hodge_fit.hpp"

namespace cwm::study {

// The design's "healthy" bands: conservative 0.6-0.9 ("dominant"), solenoidal 0.1-0.3
// ("moderate"), harmonic < 0.1 ("small").
struct HodgeBands {
  double conservative_lo = 0.6, conservative_hi = 0.9;
  double solenoidal_lo = 0.1, solenoidal_hi = 0.3;
  double harmonic_max = 0.1;
};

struct HodgeVerdict {
  bool healthy = false;
  std::string reason;  // "all in band", or each ratio outside its band: "conservative 0.46 < 0.6; ..."
  std::string word() const { return healthy ? "healthy" : "unhealthy"; }
};

// The verdict of the bands on (conservative, solenoidal, harmonic); NaN fails its band.
HodgeVerdict hodge_verdict(double conservative, double solenoidal, double harmonic, const HodgeBands& bands = {});

// hodge_fit's model fits: the bases (potential degree, stream-function degree), smallest first,
// and the fit points per fit.
std::vector<std::pair<int, int>> model_fit_bases(bool quick);
Index model_fit_samples(bool quick);

// The options of one model fit of hodge_fit: basis (p, q), `samples` fit points drawn from `seed`
// (the held-out points are the same draw's second stream, ball_sampling.hpp).
fits::HodgeFitOptions model_fit_options(int p, int q, Index samples, std::uint64_t seed);

}  // namespace cwm::study

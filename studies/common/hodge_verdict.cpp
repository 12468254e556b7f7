// The design's Hodge bands and hodge_fit's model-fit settings (hodge_verdict.hpp).
#include "common/hodge_verdict.hpp"

#include <cmath>
#include <cstdio>

namespace cwm::study {

namespace {

std::string three_digits(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Appends "<name> <v> <op> <bound>" to `reason` when v is outside [lo, hi] (or NaN).
void check(const char* name, double v, double lo, double hi, std::string& reason) {
  std::string why;
  if (std::isnan(v)) why = std::string(name) + " is NaN";
  else if (v < lo) why = std::string(name) + " " + three_digits(v) + " < " + three_digits(lo);
  else if (v > hi) why = std::string(name) + " " + three_digits(v) + " > " + three_digits(hi);
  if (!why.empty()) reason += (reason.empty() ? "" : "; ") + why;
}

}  // namespace

HodgeVerdict hodge_verdict(double conservative, double solenoidal, double harmonic, const HodgeBands& b) {
  HodgeVerdict v;
  check("conservative", conservative, b.conservative_lo, b.conservative_hi, v.reason);
  check("solenoidal", solenoidal, b.solenoidal_lo, b.solenoidal_hi, v.reason);
  check("harmonic", harmonic, -INFINITY, b.harmonic_max, v.reason);
  v.healthy = v.reason.empty();
  if (v.healthy) v.reason = "all in band";
  return v;
}

std::vector<std::pair<int, int>> model_fit_bases(bool quick) {
  if (quick) return {{0, 0}, {1, 1}};
  return {{0, 0}, {1, 0}, {2, 0}, {1, 1}, {2, 1}};
}

Index model_fit_samples(bool quick) { return quick ? 300 : 3000; }

fits::HodgeFitOptions model_fit_options(int p, int q, Index samples, std::uint64_t seed) {
  fits::HodgeFitOptions o;
  o.phi_degree = p, o.curl_degree = q;
  o.samples = samples;
  o.seed = seed;
  return o;
}

}  // namespace cwm::study

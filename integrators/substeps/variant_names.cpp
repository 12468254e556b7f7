// Names and descriptions of the sub-step variants (variant_names.hpp).
#include "integrators/substeps/variant_names.hpp"

namespace cwm {
namespace {

using Docs = std::vector<std::pair<std::string, std::string>>;

template <class E>
struct Named {
  const char* name;
  E value;
};

template <class E, size_t N>
E parse_named(const std::string& name, const Named<E> (&table)[N], const char* what) {
  std::string known;
  for (const auto& t : table) {
    if (name == t.name) return t.value;
    known += known.empty() ? "" : ", ";
    known += t.name;
  }
  throw InputError(std::string("unknown ") + what + " '" + name + "' (known: " + known + ")");
}

template <class E, size_t N>
std::string name_of(E value, const Named<E> (&table)[N]) {
  for (const auto& t : table)
    if (t.value == value) return t.name;
  return "?";
}

constexpr Named<RotationVariant> kRotations[] = {{"boris-reference", RotationVariant::BorisReference},
                                                 {"boris", RotationVariant::Boris},
                                                 {"cayley", RotationVariant::Cayley},
                                                 {"exp", RotationVariant::Exp},
                                                 {"naive", RotationVariant::Naive}};
constexpr Named<DriftVariant> kDrifts[] = {{"seed", DriftVariant::Seed},
                                           {"exp", DriftVariant::Exp},
                                           {"geodesic", DriftVariant::Geodesic},
                                           {"euclidean", DriftVariant::Euclidean}};
constexpr Named<KickVariant> kKicks[] = {{"squashed", KickVariant::Squashed}, {"plain", KickVariant::Plain}};
constexpr Named<Metric> kMetrics[] = {{"poincare", Metric::Poincare}, {"flat", Metric::Flat}};
constexpr Named<MetricFactors> kFactors[] = {{"reference", MetricFactors::Reference},
                                             {"exact", MetricFactors::Exact}};

}  // namespace

RotationVariant parse_rotation_variant(const std::string& n) { return parse_named(n, kRotations, "rotation variant"); }
DriftVariant parse_drift_variant(const std::string& n) { return parse_named(n, kDrifts, "drift variant"); }
KickVariant parse_kick_variant(const std::string& n) { return parse_named(n, kKicks, "kick variant"); }
Metric parse_metric_name(const std::string& n) { return parse_named(n, kMetrics, "metric"); }
MetricFactors parse_metric_factors(const std::string& n) { return parse_named(n, kFactors, "metric factors"); }

std::string to_string(RotationVariant v) { return name_of(v, kRotations); }
std::string to_string(DriftVariant v) { return name_of(v, kDrifts); }
std::string to_string(KickVariant v) { return name_of(v, kKicks); }
std::string to_string(Metric m) { return name_of(m, kMetrics); }
std::string to_string(MetricFactors f) { return name_of(f, kFactors); }

const Docs& rotation_variant_docs() {
  static const Docs d = {
      {"boris-reference", "p' = p + T p, p+ = p + 2/(1 + sum T_ij^2) T p' (the reference; |p| error ~ |T|^4)"},
      {"boris", "classic Boris, factor 2/(1 + sum T_ij^2 / 2): norm-exact for single-plane T only"},
      {"cayley", "(I - T)^-1 (I + T) p by LU: orthogonal for every antisymmetric T, second order"},
      {"exp", "exp(2T) p: the exact flow of dp/dt = beta lambda^-2 F p at frozen z"},
      {"naive", "p + 2 T p: first order, |p| grows like |T|^2"}};
  return d;
}
const Docs& drift_variant_docs() {
  static const Docs d = {
      {"seed", "the reference: exp_z(tau (v - tau/2 Gamma(z)[v,v])), v = lambda^-2 p; p unchanged"},
      {"exp", "exp_z(tau lambda^-2 p) without the Christoffel correction; p unchanged"},
      {"geodesic", "exact flow of 1/2 lambda^-2 |p|^2: geodesic position, p transported (p = lambda^2 dz/dt)"},
      {"euclidean", "z + tau lambda^-2 p (projected); p unchanged"}};
  return d;
}
const Docs& kick_variant_docs() {
  static const Docs d = {{"squashed", "p -= tau psi_Fmax(force - control) (CFL squashing when F_max > 0)"},
                         {"plain", "p -= tau (force - control)"}};
  return d;
}
const Docs& metric_docs() {
  static const Docs d = {{"poincare", "the Poincare ball, lambda = 2 / (1 - |z|^2)"},
                         {"flat", "R^D: lambda = 1, no curvature terms, no projection"}};
  return d;
}
const Docs& metric_factor_docs() {
  static const Docs d = {
      {"reference", "the reference's clamps and epsilons (lambda^-2 = 1/(lambda^2 + 1e-6), Mobius +1e-5, ...)"},
      {"exact", "epsilon-free: lambda^-2 = ((1 - |z|^2)/2)^2, exact Mobius addition and exp map"}};
  return d;
}

}  // namespace cwm

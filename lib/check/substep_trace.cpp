// Sub-step traces (substep_trace.hpp): reading the other side's, comparing, naming.
#include "check/substep_trace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace cwm::check {

std::optional<SubStepTrace> read_other_trace(const io::File& other, Index H, Index S, Index B, Index D) {
  const io::Tensor* z = find_other(other, kTraceZ);
  const io::Tensor* p = find_other(other, kTraceP);
  if (!z && !p) return std::nullopt;
  if (!z || !p) throw InputError(std::string("sub-step traces need both ") + kTraceZ + " and " + kTraceP + " [H, S, B, D]");
  const std::vector<int64_t> shape{H, S, B, D};
  SubStepTrace t(H, S, B, D);
  for (const auto& [name, tensor, out] : {std::tuple{kTraceZ, z, &t.z}, std::tuple{kTraceP, p, &t.p}}) {
    if (tensor->shape != shape)
      throw InputError(std::string(name) + " has shape " + io::shape_string(tensor->shape) + ", the oracle's is " +
                       io::shape_string(shape) + " (S = " + std::to_string(S) + " sub-steps per horizon step)");
    *out = tensor->to_doubles();
    for (size_t i = 0; i < out->size(); ++i)
      if (!std::isfinite((*out)[i]))
        throw InputError(std::string("the other side's ") + name + " holds NaN or Inf (element " + std::to_string(i) + ")");
  }
  return t;
}

namespace {

double scaled(double x, double y) { return std::abs(x - y) / std::max(1.0, std::abs(y)); }

std::string trace_at(Index t, Index s, Index b, Index i) {
  std::ostringstream o;
  o << "b=" << b << " t=" << t << " s=" << s << " i=" << i;
  return o.str();
}

}  // namespace

TraceComparison compare_traces(const SubStepTrace& ref, const SubStepTrace& flt, const SubStepTrace& other,
                               OtherDType dtype, const std::vector<uint8_t>& excluded,
                               const std::vector<uint8_t>& float_excluded) {
  const Index H = ref.H, S = ref.S, B = ref.B, D = ref.D;
  const auto flat = [&](Index t, Index s, Index b, Index i) { return size_t(((t * S + s) * B + b) * D + i); };
  // The float32 tolerance per (t, s): the float path's error over both tensors, as check_rollout
  // measures the per-step outputs'.
  std::vector<double> tol(size_t(H * S), kFloat64Tolerance);
  if (dtype == OtherDType::Float32)
    for (Index t = 0; t < H; ++t)
      for (Index s = 0; s < S; ++s) {
        double e = 0;
        for (Index b = 0; b < B; ++b) {
          if (float_excluded[size_t(b * H + t)]) continue;
          for (Index i = 0; i < D; ++i) {
            const size_t k = flat(t, s, b, i);
            e = std::max({e, scaled(flt.z[k], ref.z[k]), scaled(flt.p[k], ref.p[k])});
          }
        }
        tol[size_t(t * S + s)] = kFloatSlack * e + kFloorEps * std::numeric_limits<float>::epsilon();
      }
  const double eps = dtype == OtherDType::Float32 ? std::numeric_limits<float>::epsilon() : std::numeric_limits<double>::epsilon();

  TraceComparison c;
  for (const auto& [name, mine, theirs] : {std::tuple{kTraceZ, &ref.z, &other.z}, std::tuple{kTraceP, &ref.p, &other.p}}) {
    TensorRow row;
    row.name = name, row.shape = {H, S, B, D};
    double worst_ratio = -1;
    // Memory order is (t, s, b, i): the first failing element is the earliest sub-step.
    for (Index t = 0; t < H; ++t)
      for (Index s = 0; s < S; ++s)
        for (Index b = 0; b < B; ++b)
          for (Index i = 0; i < D; ++i) {
            if (excluded[size_t(b * H + t)]) {
              ++row.excluded;
              continue;
            }
            ++row.compared;
            const size_t k = flat(t, s, b, i);
            const double err = scaled((*theirs)[k], (*mine)[k]), tl = tol[size_t(t * S + s)];
            row.max_abs = std::max(row.max_abs, std::abs((*theirs)[k] - (*mine)[k]));
            row.max_scaled = std::max(row.max_scaled, err);
            if (err / tl > worst_ratio) worst_ratio = err / tl, row.worst_at = trace_at(t, s, b, i), row.tolerance = tl;
            if (err > tl) {
              if (row.failing == 0) {
                row.first_failing_step = int(t), row.first_failing_at = trace_at(t, s, b, i);
                if (!c.first || t < c.first->t || (t == c.first->t && s < c.first->s))
                  c.first = SubStepDeparture{t, s, name, row.first_failing_at};
              }
              ++row.failing;
            }
          }
    if (worst_ratio <= 0) row.worst_at = std::string(1, '-');  // (a literal here trips GCC 12's -Wrestrict)
    row.eps_units = row.max_scaled / eps;
    row.pass = row.failing == 0;
    c.rows.push_back(row);
  }
  return c;
}

std::string substep_name(const Scheme& scheme, Index N, Index s) {
  const Index L = static_cast<Index>(scheme.steps.size());
  std::ostringstream o;
  o << "sub-step " << s << " (" << scheme.steps[size_t(s % L)].op;
  if (N > 1) o << "; letter " << s % L << " of BAOAB step " << s / L << " of " << N;
  o << ")";
  return o.str();
}

}  // namespace cwm::check

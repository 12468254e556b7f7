// Simulation and storage of identification trajectories (trajectories.hpp).
#include "integrators/fits/trajectories.hpp"

#include <nlohmann/json.hpp>

#include "integrators/fits/ball_sampling.hpp"
#include "integrators/fits/identification_model.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"

namespace cwm::fits {
namespace {

constexpr std::uint64_t kMomentumCall = (1ull << 32) + 1;

std::string full_field_spec(const TrajectorySetup& s, double alpha) {
  const std::string drive = "hyperbolic-drive:alpha=" + fields::format_param(alpha);
  return s.field.empty() ? drive : drive + "+" + s.field;
}

void check_setup(const TrajectorySetup& s) {
  if (s.dim < 1) throw InputError("trajectories: dimension must be >= 1");
  if (!(s.dt > 0)) throw InputError("trajectories: dt must be > 0");
  if (s.steps < 1) throw InputError("trajectories: need at least one step");
  if (s.particles < 1) throw InputError("trajectories: need at least one particle");
  if (!(s.init_radius > 0 && s.init_radius < 1)) throw InputError("trajectories: init radius must lie in (0, 1)");
}

Mat<double> stacked(const std::vector<Mat<double>>& v) {
  const Index S = Index(v.size()), B = v.front().rows(), D = v.front().cols();
  Mat<double> m(S, B * D);
  for (Index t = 0; t < S; ++t) m.row(t) = Eigen::Map<const RowVec<double>>(v[size_t(t)].data(), B * D);
  return m;
}

std::vector<Mat<double>> unstacked(const Mat<double>& m, Index B, Index D) {
  std::vector<Mat<double>> v;
  for (Index t = 0; t < m.rows(); ++t) v.push_back(Eigen::Map<const Mat<double>>(m.row(t).data(), B, D));
  return v;
}

}  // namespace

Trajectories simulate_trajectories(const TrajectorySetup& s, PhysicalParams truth, double noise_sigma) {
  check_setup(s);
  const IdentificationScheme sch = make_identification_scheme(s.scheme, s.dt);
  truth[ParamId::KickWeight] = sch.kick_total;
  const auto field = fields::make_field<double>(full_field_spec(s, truth[ParamId::Alpha]), s.dim);
  Stepper<double> stepper(sch.scheme, identification_step_params(sch, truth[ParamId::Gamma], truth[ParamId::BetaCurl]));
  Trajectories t;
  t.setup = s;
  t.truth = truth;
  t.z0 = sample_ball(s.particles, s.dim, s.init_radius, s.seed, 0);
  t.p0.resize(s.particles, s.dim);
  for (Index b = 0; b < s.particles; ++b)
    for (Index d = 0; d < s.dim; ++d) t.p0(b, d) = s.init_momentum * philox_normal(s.seed, kMomentumCall, b, d);
  ZeroNoise<double> zero;
  Mat<double> z = t.z0, p = t.p0;
  integrate(stepper, z, p, *field, zero, s.steps, [&](const StepState<double>& st) {
    if (!st.z.allFinite() || !st.p.allFinite())
      throw InputError("trajectories: the simulation diverged at step " + std::to_string(st.step));
    t.z_clean.push_back(st.z);
    t.p.push_back(st.p);
  }, Phi::Skip);
  return with_noise(std::move(t), noise_sigma, s.seed + 1);
}

Trajectories with_noise(Trajectories t, double sigma, std::uint64_t seed) {
  if (!(sigma >= 0)) throw InputError("trajectories: noise sigma must be >= 0");
  t.noise_sigma = sigma;
  t.z = t.z_clean;
  if (sigma > 0)
    for (size_t n = 0; n < t.z.size(); ++n)
      for (Index b = 0; b < t.z[n].rows(); ++b)
        for (Index d = 0; d < t.z[n].cols(); ++d) t.z[n](b, d) += sigma * philox_normal(seed, n, b, d);
  return t;
}

io::File trajectories_file(const Trajectories& t) {
  const TrajectorySetup& s = t.setup;
  const int64_t S = s.steps, B = s.particles, D = s.dim;
  io::File f;
  f.tensors["z0"] = io::from_matrix(t.z0, {B, D});
  f.tensors["p0"] = io::from_matrix(t.p0, {B, D});
  f.tensors["z"] = io::from_matrix(stacked(t.z), {S, B, D});
  f.tensors["z_clean"] = io::from_matrix(stacked(t.z_clean), {S, B, D});
  f.tensors["p"] = io::from_matrix(stacked(t.p), {S, B, D});
  f.metadata["format"] = "cwm-trajectories/1";
  f.metadata["scheme"] = s.scheme;
  f.metadata["field"] = s.field;
  nlohmann::json j = {{"dt", s.dt},         {"steps", s.steps},
                      {"particles", s.particles}, {"dim", s.dim},
                      {"init_radius", s.init_radius}, {"init_momentum", s.init_momentum},
                      {"seed", s.seed},     {"noise_sigma", t.noise_sigma}};
  f.metadata["setup"] = j.dump();
  nlohmann::json truth;
  for (ParamId id : kAllParams) truth[param_name(id)] = t.truth[id];
  f.metadata["truth"] = truth.dump();
  return f;
}

Trajectories read_trajectories(const io::File& f, const std::string& what) {
  const auto meta = [&](const std::string& key) -> const std::string& {
    const auto it = f.metadata.find(key);
    if (it == f.metadata.end()) throw InputError(what + ": not a trajectory file (no __metadata__." + key + ")");
    return it->second;
  };
  if (meta("format") != "cwm-trajectories/1")
    throw InputError(what + ": unknown trajectory format '" + meta("format") + "' (expected cwm-trajectories/1)");
  Trajectories t;
  TrajectorySetup& s = t.setup;
  s.scheme = meta("scheme");
  s.field = meta("field");
  try {
    const nlohmann::json j = nlohmann::json::parse(meta("setup"));
    s.dt = j.at("dt").get<double>();
    s.steps = j.at("steps").get<int>();
    s.particles = j.at("particles").get<Index>();
    s.dim = j.at("dim").get<int>();
    s.init_radius = j.at("init_radius").get<double>();
    s.init_momentum = j.at("init_momentum").get<double>();
    s.seed = j.at("seed").get<std::uint64_t>();
    t.noise_sigma = j.at("noise_sigma").get<double>();
    const nlohmann::json tr = nlohmann::json::parse(meta("truth"));
    for (ParamId id : kAllParams) t.truth[id] = tr.at(param_name(id)).get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(what + ": bad trajectory metadata: " + std::string(e.what()));
  }
  check_setup(s);
  const int64_t S = s.steps, B = s.particles, D = s.dim;
  t.z0 = io::as_matrix(f.at("z0"), "z0", {B, D});
  t.p0 = io::as_matrix(f.at("p0"), "p0", {B, D});
  t.z = unstacked(io::as_matrix(f.at("z"), "z", {S, B, D}), B, D);
  if (f.has("z_clean")) t.z_clean = unstacked(io::as_matrix(f.at("z_clean"), "z_clean", {S, B, D}), B, D);
  if (f.has("p")) t.p = unstacked(io::as_matrix(f.at("p"), "p", {S, B, D}), B, D);
  for (const Mat<double>& zt : t.z)
    if (!zt.allFinite()) throw InputError(what + ": observed positions are not finite");
  return t;
}

}  // namespace cwm::fits

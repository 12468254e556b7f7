// Gradient checks of world-model computations in weight space: the reverse-mode gradient
// (Gradients, plus cotangents of explicit inputs) against WorldModel<Jet> forward mode and
// central differences of WorldModel<double>, along random directions in (weights, inputs).
//
// The reference differentiates spectral normalisation with the final power-iteration vectors
// held constant; forward mode and finite differences differentiate through the iteration. The
// two agree when the buffers _u are converged singular vectors (sigma is then stationary in u
// and v), so these checks run on models whose buffers were converged first.
#pragma once
#include "grad/gradients.hpp"
#include "grad/spectral_training.hpp"
#include "grad_check.hpp"
#include "model/model_io.hpp"

namespace cwm::test {

// The scalar type of a WorldModel<T>.
template <class M>
struct ModelScalar;
template <class T>
struct ModelScalar<WorldModel<T>> {
  using type = T;
};
template <class M>
using ModelScalarOf = typename ModelScalar<std::decay_t<M>>::type;

// Power-iterates every _u to the top left singular vector of its weight.
inline WorldModelParams<double> with_converged_buffers(WorldModelParams<double> w, const ModelConfig& c) {
  for_each_spectral_layer<double>(w, c, [](nn::SpectralLinear<double>& s) {
    Vec<double> u = s.u.col(0);
    for (int i = 0; i < 5000; ++i) u = nn::normalized<double>(s.weight * nn::normalized<double>(Vec<double>(s.weight.transpose() * u)));
    s.u.col(0) = u;
  });
  return w;
}

// Random directions over the trainable weights (zero elsewhere).
inline WorldModelParams<double> random_weight_direction(const WorldModelParams<double>& like, const ModelConfig& c,
                                                        std::mt19937_64& rng) {
  WorldModelParams<double> d = like;
  visit_params<double>(d, c, [&](const std::string& name, Mat<double>& m, const std::vector<int64_t>&, ParamRole role) {
    if (is_trainable(name, role)) m = random_matrix(m.rows(), m.cols(), rng);
    else m.setZero();
  });
  return d;
}

inline std::vector<Mat<double>*> trainable_tensors(WorldModelParams<double>& w, const ModelConfig& c) {
  std::vector<Mat<double>*> v;
  visit_trainable<double>(w, c, [&](const std::string&, Mat<double>& m, const std::vector<int64_t>&) { v.push_back(&m); });
  return v;
}

// Along a random direction d of the trainable weights: <G, d> (the reverse-mode gradient's
// directional derivative) and the extrapolated central difference of f(w + s d) at s = 0
// (richardson_derivative with step 1e-4). f maps weights to the loss.
struct WeightDirectional {
  double reverse = 0, fd = 0;
};
template <class F>
WeightDirectional weight_directional(const F& f, const WorldModelParams<double>& w, const ModelConfig& c, Gradients& G,
                                     std::mt19937_64& rng) {
  WorldModelParams<double> d = random_weight_direction(w, c, rng);
  const auto dt = trainable_tensors(d, c);
  WeightDirectional r;
  size_t j = 0;
  G.visit([&](const std::string&, Mat<double>& gm, const std::vector<int64_t>&) { r.reverse += (gm.array() * dt[j++]->array()).sum(); });
  r.fd = richardson_derivative(
      [&](double s) {
        WorldModelParams<double> ws = w;
        const auto wt = trainable_tensors(ws, c);
        for (size_t t = 0; t < wt.size(); ++t) *wt[t] += s * *dt[t];
        return f(ws);
      },
      1e-4);
  return r;
}

// f(const WorldModel<T>&, const std::vector<Mat<T>>& inputs) -> T for T = double and Jet.
template <class F>
::testing::AssertionResult model_gradient_agrees(const F& f, const ModelConfig& c, const WorldModelParams<double>& w,
                                                 const std::vector<Mat<double>>& x, Gradients gw, const std::vector<Mat<double>>& gx,
                                                 std::mt19937_64& rng, int n = 2, double tol_jet = 1e-9, double tol_fd = 1e-5,
                                                 std::vector<bool> vary_x = {}) {
  if (vary_x.empty()) vary_x.assign(x.size(), true);
  const double h = 1e-6;
  for (int k = 0; k < n; ++k) {
    WorldModelParams<double> dir = random_weight_direction(w, c, rng);
    std::vector<Mat<double>> dx;
    for (size_t i = 0; i < x.size(); ++i)
      dx.push_back(vary_x[i] ? random_matrix(x[i].rows(), x[i].cols(), rng) : Mat<double>(Mat<double>::Zero(x[i].rows(), x[i].cols())));
    // reverse
    double rev = 0;
    const auto dt = trainable_tensors(dir, c);
    size_t j = 0;
    gw.visit([&](const std::string&, Mat<double>& g, const std::vector<int64_t>&) { rev += (g.array() * dt[j++]->array()).sum(); });
    for (size_t i = 0; i < x.size(); ++i)
      if (gx[i].size()) rev += (gx[i].array() * dx[i].array()).sum();
    // forward mode
    WorldModelParams<Jet> wj = cast_params<Jet>(w, c);
    {
      std::vector<Mat<Jet>*> jt;
      visit_trainable<Jet>(wj, c, [&](const std::string&, Mat<Jet>& m, const std::vector<int64_t>&) { jt.push_back(&m); });
      for (size_t t = 0; t < jt.size(); ++t)
        for (Index e = 0; e < jt[t]->size(); ++e) jt[t]->data()[e].v[0] = dt[t]->data()[e];
    }
    std::vector<Mat<Jet>> xj;
    for (size_t i = 0; i < x.size(); ++i) xj.push_back(jet_along(x[i], dx[i]));
    const double jet = f(WorldModel<Jet>(c, wj), xj).v[0];
    // central differences
    auto shifted = [&](double s) {
      WorldModelParams<double> ws = w;
      const auto wt = trainable_tensors(ws, c);
      for (size_t t = 0; t < wt.size(); ++t) *wt[t] += s * *dt[t];
      std::vector<Mat<double>> xs = x;
      for (size_t i = 0; i < x.size(); ++i) xs[i] += s * dx[i];
      return f(WorldModel<double>(c, ws), xs);
    };
    const double fd = (shifted(h) - shifted(-h)) / (2 * h);
    const double scale = std::max(1.0, std::abs(jet));
    if (!(std::abs(rev - jet) <= tol_jet * scale) || !(std::abs(rev - fd) <= tol_fd * scale))
      return ::testing::AssertionFailure() << "direction " << k << ": reverse " << rev << ", jet " << jet << ", fd " << fd
                                           << " (|rev - jet| = " << std::abs(rev - jet) << ", |rev - fd| = " << std::abs(rev - fd) << ")";
  }
  return ::testing::AssertionSuccess();
}

}  // namespace cwm::test

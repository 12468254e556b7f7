// The cost of the exact conservative force (issue 13): grad::exact_force_terms against the direct
// heads' force_terms on the shipped default model (d_model 128, D = 16, K = 8) at uniform chart
// weights, B in {1, 64, 256}, one thread. exact_force_terms pays one forward and one reverse pass
// of each of the potential net's two heads; force_terms pays the two forwards alone, so the ratio
// exact / direct is the price of the gradient.
//   ./build/tests/exact_force_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <string>

#include "grad/exact_force.hpp"
#include "random/noise.hpp"
#include "model/model_io.hpp"

namespace {

using namespace cwm;

const WorldModel<double>& shipped_model() {
  static const WorldModel<double> m =
      load_world_model(std::string(CWM_SOURCE_DIR) + "/results/model/default.weights.safetensors");
  return m;
}

// B points at radius 0.5 in seeded directions, with uniform router weights.
void points(Index B, Mat<double>& z, Mat<double>& rw) {
  const ModelConfig& c = shipped_model().config();
  PhiloxNoise<double> draws(3);
  z.resize(B, c.latent_dim);
  draws.normal(z);
  for (Index b = 0; b < B; ++b) z.row(b) *= 0.5 / z.row(b).norm();
  rw = Mat<double>::Constant(B, c.num_charts, 1.0 / c.num_charts);
}

void BM_DirectForceTerms(benchmark::State& state) {
  Mat<double> z, rw;
  points(state.range(0), z, rw);
  for (auto _ : state) {
    const ForceTerms<double> t = shipped_model().force_terms(z, rw);
    benchmark::DoNotOptimize(t.force.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_ExactForceTerms(benchmark::State& state) {
  Mat<double> z, rw;
  points(state.range(0), z, rw);
  const WorldModel<double>& m = shipped_model();
  const grad::ModelPlans P = grad::form_plans(m.config(), m.params());
  for (auto _ : state) {
    const ForceTerms<double> t = grad::exact_force_terms(m, P, z, rw);
    benchmark::DoNotOptimize(t.force.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

BENCHMARK(BM_DirectForceTerms)->Arg(1)->Arg(64)->Arg(256)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ExactForceTerms)->Arg(1)->Arg(64)->Arg(256)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

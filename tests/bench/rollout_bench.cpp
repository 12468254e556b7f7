// World-model rollout speed (issue 2): H = 8, N = 3, D = 16, A = 6, K = 8, B in {1, 64, 256},
// d_model in {32, 128}, double and float, one thread. Reports ms per rollout, analytic flops,
// GFLOP/s, the fraction of one core's AVX2-FMA peak and the speed-up over the PyTorch reference.
// BM_RolloutTorchD32 is the call the Python module's model.rollout makes (issue 16 item 4), the
// figure scripts/python-overhead.py measures the module's overhead against.
//   ./build/tests/rollout_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "core/allocator.hpp"
#include "model/flop_count.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "model/rollout_io.hpp"

namespace {

using namespace cwm;

// PyTorch reference, ms per rollout at the same H, N, D, A, K, float64, one thread, measured on a
// quiet machine of this kind (issue 15, December 2026; the issue-2 figures they replace were taken
// under load).
double pytorch_ms(int B, int d) {
  if (d == 32) return B == 1 ? 91 : B == 64 ? 357 : 1200;
  return B == 1 ? 151 : B == 64 ? 1806 : 7916;
}

// One core's peak: 2 FMA pipes x (256-bit / scalar bits) lanes x 2 flops x clock (x86-64-v3 build).
double peak_gflops(bool is_float) {
  const double ghz = 2.6;  // nominal clock of this machine kind (lscpu)
  return 2 * (is_float ? 8 : 4) * 2 * ghz;
}

template <class T>
void BM_Rollout(benchmark::State& state) {
  const int B = int(state.range(0)), d = int(state.range(1)), H = 8;
  const bool with_prepare = state.range(2) != 0;
  ModelConfig c;
  c.d_model = d;
  WorldModel<T> m(c, cast_params<T>(init_params(c, 1), c));
  PhiloxNoise<T> inputs(2);
  Mat<T> z0(B, c.latent_dim), actions(B, H * c.action_dim), r(B, c.num_charts);
  inputs.normal(z0), inputs.normal(actions), inputs.normal(r);
  for (Index b = 0; b < B; ++b) z0.row(b) *= T(0.5) / z0.row(b).norm();
  const Mat<T> rw0 = softmax_rows(r);
  uint64_t seed = 0;
  for (auto _ : state) {
    if (with_prepare) m.prepare();
    PhiloxNoise<T> noise(seed++);
    auto o = rollout(m, z0, actions, rw0, noise);
    benchmark::DoNotOptimize(o.z_trajectory.data());
  }
  const RolloutFlops f = rollout_flops(c, H);
  const double flops = f.per_sample_rollout * B + (with_prepare ? f.prepare : 0.0);
  state.counters["flops"] = flops;
  state.counters["GFLOP/s"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(std::string(std::is_same_v<T, float> ? "float" : "double") + (with_prepare ? " prepare+rollout" : " rollout"));
}

void add_args(benchmark::internal::Benchmark* b) {
  for (int prep : {0, 1})
    for (int d : {32, 128})
      for (int B : {1, 64, 256}) b->Args({B, d, prep});
  b->ArgNames({"B", "d", "prepare"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK_TEMPLATE(BM_Rollout, double)->Apply(add_args);
BENCHMARK_TEMPLATE(BM_Rollout, float)->Apply(add_args);

// The shipped d_model-32 model (results/model/torch-d32), H = 8, with the thermostat's Philox(0)
// draws: exactly what model.rollout(z0, actions, rw0, seed=0) computes in Python, without the
// module's validation and conversions. With CWM_BENCH_INPUTS_DIR set, the inputs are written
// there (inputs-B<B>.safetensors) so that the timing script calls the module with the same ones.
void BM_RolloutTorchD32(benchmark::State& state) {
  static const WorldModel<double> m = load_world_model(CWM_SOURCE_DIR "/results/model/torch-d32.weights.safetensors");
  const ModelConfig& c = m.config();
  const Index B = state.range(0), H = 8;
  PhiloxNoise<double> inputs(2);
  Mat<double> z0(B, c.latent_dim), actions(B, H * c.action_width()), r(B, c.num_charts);
  inputs.normal(z0), inputs.normal(actions), inputs.normal(r);
  for (Index b = 0; b < B; ++b) z0.row(b) *= 0.5 / z0.row(b).norm();
  const Mat<double> rw0 = softmax_rows(r);
  if (const char* dir = std::getenv("CWM_BENCH_INPUTS_DIR")) {
    io::File f;
    f.tensors["input.z0"] = io::from_matrix(z0, {B, c.latent_dim});
    f.tensors["input.actions"] = io::from_matrix(actions, {B, H, c.action_width()});
    f.tensors["input.rw0"] = io::from_matrix(rw0, {B, c.num_charts});
    io::write_atomic(std::string(dir) + "/inputs-B" + std::to_string(B) + ".safetensors", f);
  }
  for (auto _ : state) {
    PhiloxNoise<double> noise(0);
    auto o = rollout(m, z0, actions, rw0, noise);
    benchmark::DoNotOptimize(o.z_trajectory.data());
  }
  state.counters["flops"] = rollout_flops(c, H).per_sample_rollout * double(B);
  state.SetLabel("double torch-d32");
}
BENCHMARK(BM_RolloutTorchD32)->Args({1, 32})->Args({256, 32})->ArgNames({"B", "d"})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// Adds the derived columns that need the measured time: fraction of peak and speed-up.
class ReportWithSpeedup : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    std::vector<Run> copy = runs;
    for (auto& r : copy) {
      const std::string name = r.benchmark_name();
      const bool is_float = name.find("float") != std::string::npos;
      int B = 0, d = 0;
      std::sscanf(name.substr(name.find("B:")).c_str(), "B:%d/d:%d", &B, &d);
      const double ms = r.GetAdjustedRealTime();  // in the benchmark's unit (ms)
      const double gflops = r.counters["flops"].value * 1e-9 / (ms * 1e-3);
      r.counters["peak_frac"] = gflops / peak_gflops(is_float);
      r.counters["speedup"] = pytorch_ms(B, d) / ms;
    }
    ConsoleReporter::ReportRuns(copy);
  }
};

int main(int argc, char** argv) {
  cwm::tune_allocator_for_batches();
  benchmark::Initialize(&argc, argv);
  ReportWithSpeedup reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
}

// Stepping throughput of the splitting schemes, in particle-steps per second (items_per_second):
//   analytic/<scheme>           D = 16, double, one thread, hyperbolic-drive + rank2-curl, B = 256,
//                               T_c = 0.1 (Philox thermostat draws), each preset with its defaults
//   analytic-ziggurat/<scheme>  the same with the philox-ziggurat normal stream (noise.hpp)
//   analytic-cold/<scheme>      the same at T_c = 0 (no draws): the cost of the sub-steps alone
//   analytic-rotation/<variant> BAOAB with each rotation variant
//   analytic-drift/<variant>    BAOAB with each drift variant
//   analytic-batch/<B>          BAOAB at B = 64 ... 16384 (the [B, D^2] curl leaves the caches)
//   world-model/<scheme>        the learned field of golden/default (D = 16, d_model = 32), B = 64
//   noise/<stream>              [256, 16] standard normals per call, items = normals
// Run: build-*/tests/integrators_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "integrators/fields/field_spec.hpp"
#include "model/world_model_field.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "model/model_io.hpp"

namespace cwm {
namespace {

constexpr int kDim = 16;

// Benchmarks get no CWM_GOLDEN_DIR definition (cmake/cwm_helpers.cmake); like CMake's default,
// the golden vectors are beside the source tree, unless $CWM_GOLDEN_DIR says otherwise.
std::string golden_dir() {
  if (const char* d = std::getenv("CWM_GOLDEN_DIR")) return d;
  const std::string here = __FILE__;  // <source>/tests/bench/integrators_bench.cpp
  return here.substr(0, here.rfind("/tests/bench/")) + "/../shared/golden";
}

void start_state(Index B, int D, Mat<double>& z, Mat<double>& p) {
  PhiloxNoise<double> init(99);
  z.resize(B, D), p.resize(B, D);
  init.normal(z), init.normal(p);
  for (Index b = 0; b < B; ++b) z.row(b) *= (0.1 + 0.5 * double(b % 7) / 7.0) / z.row(b).norm();
  p *= 0.3;
}

void run_steps(benchmark::State& state, const Field<double>& field, const Scheme& scheme, const StepParams& par,
               Index B, NoiseStream stream = NoiseStream::Philox) {
  Mat<double> z0, p0;
  start_state(B, field.dim(), z0, p0);
  Mat<double> z = z0, p = p0;
  Stepper<double> stepper(scheme, par);
  const std::unique_ptr<NoiseSource<double>> noise = make_noise<double>(stream, 1);
  long steps = 0;
  for (auto _ : state) {
    stepper.advance(z, p, field, *noise);
    benchmark::DoNotOptimize(p.data());
    // Restart now and then so the particles stay in the region the benchmark is about.
    if (++steps % 2000 == 0) {
      state.PauseTiming();
      z = z0, p = p0;
      stepper.invalidate();
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations() * B);
  state.counters["force_evals_per_step"] = double(stepper.force_evaluations()) / double(state.iterations());
}

StepParams analytic_params(const SchemeVariants& v, double T_c) {
  StepParams par;
  apply_variants(par, v);
  par.h = 0.01, par.gamma = 1.0, par.T_c = T_c, par.beta_curl = 1.0;
  return par;
}

void register_all() {
  static const auto analytic = fields::make_field<double>("hyperbolic-drive+rank2-curl", kDim);
  const Index B = 256;
  for (const SchemePreset& preset : scheme_presets()) {
    const Scheme s = preset.scheme();
    benchmark::RegisterBenchmark(("analytic/" + preset.name).c_str(), [s, v = preset.variants, B](benchmark::State& st) {
      run_steps(st, *analytic, s, analytic_params(v, 0.1), B);
    });
  }
  for (const SchemePreset& preset : scheme_presets()) {
    const Scheme s = preset.scheme();
    benchmark::RegisterBenchmark(("analytic-ziggurat/" + preset.name).c_str(),
                                 [s, v = preset.variants, B](benchmark::State& st) {
                                   run_steps(st, *analytic, s, analytic_params(v, 0.1), B, NoiseStream::PhiloxZiggurat);
                                 });
  }
  for (const SchemePreset& preset : scheme_presets()) {
    const Scheme s = preset.scheme();
    benchmark::RegisterBenchmark(("analytic-cold/" + preset.name).c_str(),
                                 [s, v = preset.variants, B](benchmark::State& st) {
                                   run_steps(st, *analytic, s, analytic_params(v, 0.0), B);
                                 });
  }
  const Scheme baoab = find_preset("BAOAB")->scheme();
  for (const Index batch : {64, 1024, 16384})
    benchmark::RegisterBenchmark(("analytic-batch/" + std::to_string(batch)).c_str(), [baoab, batch](benchmark::State& st) {
      run_steps(st, *analytic, baoab, analytic_params(exact_variants(), 0.1), batch);
    });
  for (const auto& r : rotation_variants()) {
    SchemeVariants v = exact_variants();
    v.rotation = r.value;
    benchmark::RegisterBenchmark(("analytic-rotation/" + std::string(r.name)).c_str(), [baoab, v, B](benchmark::State& st) {
      run_steps(st, *analytic, baoab, analytic_params(v, 0.1), B);
    });
  }
  for (const auto& d : drift_variants()) {
    SchemeVariants v = exact_variants();
    v.drift = d.value;
    benchmark::RegisterBenchmark(("analytic-drift/" + std::string(d.name)).c_str(), [baoab, v, B](benchmark::State& st) {
      run_steps(st, *analytic, baoab, analytic_params(v, 0.1), B);
    });
  }

  for (const auto& [name, doc] : noise_stream_docs())
    benchmark::RegisterBenchmark(("noise/" + name).c_str(), [stream = parse_noise_stream(name)](benchmark::State& st) {
      const std::unique_ptr<NoiseSource<double>> noise = make_noise<double>(stream, 1);
      Mat<double> xi(256, kDim);
      for (auto _ : st) {
        noise->normal(xi);
        benchmark::DoNotOptimize(xi.data());
      }
      st.SetItemsProcessed(st.iterations() * xi.size());
    });

  // The learned field of the golden `default` case at uniform chart weights and a fixed action.
  static const WorldModel<double> model = load_world_model(golden_dir() + "/default.weights.safetensors");
  const Index Bw = 64;
  static WorldModelField<double> learned(model);
  const ModelConfig& c = model.config();
  learned.set_context(Mat<double>::Constant(Bw, c.num_charts, 1.0 / c.num_charts), Mat<double>::Constant(Bw, c.action_dim, 0.1));
  for (const SchemePreset& preset : scheme_presets()) {
    const Scheme s = preset.scheme();
    StepParams par = analytic_params(preset.variants, c.T_c);
    par.h = c.dt, par.gamma = c.gamma_friction, par.beta_curl = c.beta_curl;
    benchmark::RegisterBenchmark(("world-model/" + preset.name).c_str(), [s, par, Bw](benchmark::State& st) {
      run_steps(st, learned, s, par, Bw);
    });
  }
}

}  // namespace
}  // namespace cwm

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  cwm::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

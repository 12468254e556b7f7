// The whole `cwm rollout` process (issue 16 item 4): exec to exit, reading the weights and the
// inputs and writing the outputs, spawned with posix_spawn and waited for. The shipped d_model-32
// model (results/model/torch-d32.weights.safetensors; H = 8, N = 3, D = 16, A = 6, K = 8, float64,
// one thread) at B = 1 and B = 256, against the PyTorch forward pass alone (91 ms and 1200 ms,
// quiet machine; rollout_bench.cpp's pytorch_ms). The target is 20x: 4.5 ms and 60 ms. `cwm` links
// core, integrators and model only; `cwm-full` (exe:1) every library, as `cwm` did before. Beside
// the wall time, cpu_ms and faults are the child's CPU time and page faults per process.
//   ./build/tests/process_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

extern char** environ;

namespace {

namespace fs = std::filesystem;

const fs::path kWeights = fs::path(CWM_SOURCE_DIR) / "results/model/torch-d32.weights.safetensors";

fs::path executable(bool full) { return fs::path(CWM_BINARY_DIR) / "lib" / (full ? "cwm-full" : "cwm"); }

// What the child cost, from wait4's rusage: CPU time (user + system) and page faults, which a
// loaded machine disturbs far less than the wall time.
struct ChildCost {
  double cpu_ms = 0;
  long faults = 0;
};

// Runs argv[0] with the arguments to its exit; the exit code (-1 when it did not exit normally).
// `cost`, when given, receives the child's rusage.
int spawn_and_wait(const std::vector<std::string>& args, ChildCost* cost = nullptr) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  rusage ru{};
  if (wait4(pid, &status, 0, &ru) != pid) return -1;
  if (cost) {
    auto ms = [](const timeval& t) { return 1e3 * double(t.tv_sec) + 1e-3 * double(t.tv_usec); };
    cost->cpu_ms = ms(ru.ru_utime) + ms(ru.ru_stime);
    cost->faults = ru.ru_minflt + ru.ru_majflt;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// This run's scratch directory, removed at exit.
struct ScratchDir {
  fs::path path = fs::temp_directory_path() / ("cwm_process_bench_" + std::to_string(getpid()));
  ScratchDir() { fs::create_directories(path); }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// The sample inputs of batch B (made once per B by `cwm sample-inputs`).
fs::path inputs_for(int B) {
  static const ScratchDir scratch;
  const fs::path& dir = scratch.path;
  const fs::path in = dir / ("inputs_B" + std::to_string(B) + ".safetensors");
  if (!fs::exists(in) &&
      spawn_and_wait({executable(false).string(), "sample-inputs", "--weights", kWeights.string(), "--batch",
                      std::to_string(B), "--horizon", "8", "--seed", "1", "--out", in.string()}) != 0)
    throw std::runtime_error("cwm sample-inputs failed for B = " + std::to_string(B));
  return in;
}

void BM_RolloutProcess(benchmark::State& state) {
  const int B = int(state.range(0));
  const bool full = state.range(1) != 0;
  const fs::path in = inputs_for(B);
  const fs::path out = in.parent_path() / ("outputs_B" + std::to_string(B) + ".safetensors");
  const std::vector<std::string> args = {executable(full).string(), "rollout", "--weights", kWeights.string(),
                                         "--inputs", in.string(), "--out", out.string()};
  double cpu_ms = 0, faults = 0;
  for (auto _ : state) {
    ChildCost cost;
    if (spawn_and_wait(args, &cost) != 0) {
      state.SkipWithError("cwm rollout failed");
      break;
    }
    cpu_ms += cost.cpu_ms, faults += double(cost.faults);
  }
  // Per process: the child's CPU time in ms and its page faults (minor and major).
  state.counters["cpu_ms"] = benchmark::Counter(cpu_ms, benchmark::Counter::kAvgIterations);
  state.counters["faults"] = benchmark::Counter(faults, benchmark::Counter::kAvgIterations);
  const double pytorch_ms = B == 1 ? 91 : 1200;
  state.counters["pytorch_ms"] = pytorch_ms;
  state.counters["target_ms"] = pytorch_ms / 20;
  state.SetLabel(full ? "cwm-full rollout" : "cwm rollout");
}

BENCHMARK(BM_RolloutProcess)
    ->ArgsProduct({{1, 256}, {0, 1}})
    ->ArgNames({"B", "exe"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

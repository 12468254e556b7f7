// A consumer of the installed cwm package: loads a golden case's weights, rolls its inputs out
// with the injected draws and compares with the PyTorch implementation's outputs at the golden
// tolerance. Usage: consumer <weights.safetensors> <io.safetensors>; exit 0 when they agree.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "random/noise.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "model/rollout_io.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer WEIGHTS IO\n");
    return 2;
  }
  try {
    const cwm::WorldModel<double> m = cwm::load_world_model(argv[1]);
    const cwm::io::File io = cwm::io::read(argv[2]);
    const cwm::RolloutInputs in = cwm::read_rollout_inputs(io, m.config(), argv[2]);
    cwm::TensorNoise<double> noise(*in.noise, in.B, m.config().latent_dim);
    const auto out = cwm::rollout(m, in.z0, in.actions, in.rw0, noise);
    const std::vector<double> golden = io.at("output.z_trajectory").to_doubles();
    double worst = 0;
    for (size_t i = 0; i < golden.size(); ++i)
      worst = std::max(worst, std::abs(out.z_trajectory.data()[i] - golden[i]) / std::max(1.0, std::abs(golden[i])));
    std::printf("consumer: B=%lld H=%lld, worst scaled error of z_trajectory against the golden outputs %.3e\n",
                static_cast<long long>(in.B), static_cast<long long>(in.H), worst);
    return worst <= 1e-10 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}

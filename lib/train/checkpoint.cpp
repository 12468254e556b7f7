#include "train/checkpoint.hpp"

#include <cstring>
#include <iomanip>
#include <sstream>

#include "model/model_io.hpp"

namespace cwm::train {

void save_checkpoint(const std::string& path, WorldModelParams<double>& w, const ModelConfig& c, const Adam& adam,
                     const TrainState& s) {
  io::File f = state_dict(w, c);
  adam.save(f, kOptimizerPrefix);
  f.metadata["train_state"] =
      nlohmann::json{{"epochs_done", s.epochs_done}, {"noise_calls", s.noise_calls}, {"run", s.run}}.dump();
  io::write_atomic(path, f);
}

Checkpoint load_checkpoint(const std::string& path) {
  Checkpoint k;
  k.file = io::read(path);
  const auto it = k.file.metadata.find("train_state");
  if (it == k.file.metadata.end()) throw InputError(path + ": not a training checkpoint (no __metadata__.train_state)");
  try {
    const nlohmann::json j = nlohmann::json::parse(it->second);
    k.state.epochs_done = j.at("epochs_done").get<int>();
    k.state.noise_calls = j.at("noise_calls").get<std::uint64_t>();
    k.state.run = j.at("run");
  } catch (const nlohmann::json::exception&) {
    throw InputError(path + ": malformed __metadata__.train_state");
  }
  k.config = config_from_metadata(k.file, path);
  io::File weights;  // the state dict alone (the reader rejects tensors it does not know)
  weights.metadata = k.file.metadata;
  for (const auto& [name, t] : k.file.tensors)
    if (name.rfind(kOptimizerPrefix, 0) != 0) weights.tensors[name] = t;
  k.params = params_from_state_dict(weights, k.config, path);
  if (k.state.epochs_done < 0) throw InputError(path + ": negative epoch count in the checkpoint");
  return k;
}

std::string dataset_fingerprint(const data::LatentDataset& ds) {
  std::uint64_t h = 1469598103934665603ull;
  auto bytes = [&](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  const int64_t dims[5] = {ds.S, ds.T, ds.D, ds.K, ds.A};
  bytes(dims, sizeof dims);
  for (const Mat<double>* m : {&ds.z_all, &ds.rw_all, &ds.actions, &ds.chart_centers})
    bytes(m->data(), size_t(m->size()) * sizeof(double));
  bytes(ds.K_all.data(), ds.K_all.size() * sizeof(int));
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << h;
  return s.str();
}

}  // namespace cwm::train

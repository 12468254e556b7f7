// The entry functions of the fuzz targets: each takes arbitrary bytes, hands them to one parser
// exactly as the CLI does, and returns normally when the parser succeeds or rejects the input
// with a cwm::InputError. Anything else -- another exception, a crash, a sanitizer report, a
// broken round trip (std::logic_error) -- escapes. libFuzzer runs them under ASan and UBSan
// (fuzz_target.cpp); the ordinary suite feeds every input that ever failed to the same function
// (fuzz_regressions_test.cpp). Header-only so that both build them from this one definition.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "integrators/fields/field_spec.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/scheme.hpp"
#include "io/safetensors.hpp"
#include "losses/loss_config.hpp"
#include "losses/loss_io.hpp"
#include "model/config.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"
#include "model/rollout_io.hpp"

namespace cwm::fuzz {

// Runs `parse`; an InputError is the clean rejection every malformed input must get.
template <class F>
void accepting_input_errors(F&& parse) {
  try {
    parse();
  } catch (const InputError&) {
  }
}

inline void require(bool ok, const std::string& what) {
  if (!ok) throw std::logic_error("fuzz property violated: " + what);
}

inline std::vector<std::byte> as_bytes(const uint8_t* data, size_t size) {
  std::vector<std::byte> b(size);
  if (size) std::memcpy(b.data(), data, size);
  return b;
}

// A safetensors file: header, dtypes, shapes, offsets, metadata. What parses must convert to
// values and write back to a file that parses to the same tensors.
inline void safetensors(const uint8_t* data, size_t size) {
  accepting_input_errors([&] {
    const io::File f = io::parse(as_bytes(data, size), "fuzz input");
    for (const auto& [name, t] : f.tensors) {
      require(t.to_doubles().size() == static_cast<size_t>(t.numel()), "to_doubles size of " + name);
      if (t.dtype != io::DType::F64 && t.dtype != io::DType::F32) t.to_int64();
    }
    const io::File again = io::parse(io::serialize(f), "fuzz round trip");
    require(again.metadata == f.metadata, "metadata survives a round trip");
    require(again.tensors.size() == f.tensors.size(), "tensor count survives a round trip");
    for (const auto& [name, t] : f.tensors) {
      const io::Tensor& u = again.at(name);
      require(u.dtype == t.dtype && u.shape == t.shape && u.bytes == t.bytes, "tensor " + name + " survives a round trip");
    }
  });
}

// The model configuration JSON (--config, __metadata__.config). What parses must write back to
// JSON that parses to the same configuration.
inline void model_config(const uint8_t* data, size_t size) {
  accepting_input_errors([&] {
    const ModelConfig c = parse_config_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz input");
    const std::string text = to_json_text(c);
    require(to_json_text(parse_config_text(text, "fuzz round trip")) == text, "config survives a round trip");
  });
}

// The loss-configuration JSON (--loss-config, __metadata__.loss_config), with the same round trip.
inline void loss_config(const uint8_t* data, size_t size) {
  accepting_input_errors([&] {
    const LossConfig c = parse_loss_config_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz input");
    const std::string text = to_json_text(c);
    require(to_json_text(parse_loss_config_text(text, "fuzz round trip")) == text, "loss config survives a round trip");
  });
}

// The scheme grammar (--scheme). A parsed scheme's canonical text must parse to the same steps.
inline void scheme(const uint8_t* data, size_t size) {
  accepting_input_errors([&] {
    const Scheme s = parse_scheme(std::string(reinterpret_cast<const char*>(data), size));
    format_totals(letter_totals(s));
    const Scheme again = parse_scheme(scheme_text(s));
    require(again.steps.size() == s.steps.size(), "scheme text keeps the step count");
    for (size_t i = 0; i < s.steps.size(); ++i)
      require(again.steps[i].op == s.steps[i].op && again.steps[i].fraction == s.steps[i].fraction,
              "scheme text keeps step " + std::to_string(i));
  });
}

// The field-spec grammar (--field): the first byte picks the dimension (1..8), the rest is the
// spec. A field that builds is evaluated once at a point inside the ball.
inline void field_spec(const uint8_t* data, size_t size) {
  if (size == 0) return;
  const int dim = 1 + data[0] % 8;
  const std::string spec(reinterpret_cast<const char*>(data + 1), size - 1);
  accepting_input_errors([&] { fields::parse_field_spec(spec); });
  accepting_input_errors([&] {
    const auto field = fields::make_field<double>(spec, dim);
    Mat<double> z = Mat<double>::Constant(2, dim, 0.1);
    z.row(1).setZero();
    FieldValues<double> v;
    field->evaluate(z, v);
    if (field->has_curl()) {
      Mat<double> F;
      field->curl(z, F);
    }
  });
}

// The inputs of `cwm rollout` and `cwm loss`: a weights file and an inputs file, both from the
// fuzzer's bytes (a little-endian uint32 gives the weights file's length, the rest is the inputs
// file), through the validation the commands run (world_model_from_file = load_cli_model without
// the file read, then read_rollout_inputs / read_loss_inputs). Inputs that pass and are small are
// also rolled out: validation must leave nothing that makes the forward pass fail.
inline void model_inputs(const uint8_t* data, size_t size) {
  if (size < 4) return;
  uint32_t n = 0;
  for (int i = 0; i < 4; ++i) n |= static_cast<uint32_t>(data[i]) << (8 * i);
  const size_t weights_size = std::min<size_t>(n, size - 4);
  const uint8_t* weights = data + 4;
  const uint8_t* inputs = weights + weights_size;
  const size_t inputs_size = size - 4 - weights_size;
  accepting_input_errors([&] {
    const WorldModel<double> m = world_model_from_file(io::parse(as_bytes(weights, weights_size), "weights"));
    const io::File in_file = io::parse(as_bytes(inputs, inputs_size), "inputs");
    accepting_input_errors([&] {
      const RolloutInputs in = read_rollout_inputs(in_file, m.config(), "inputs");
      const ModelConfig& c = m.config();
      const bool small = in.B * in.H * c.n_refine_steps <= 64 && c.d_model <= 64 && c.latent_dim <= 16 &&
                         c.num_charts <= 16 && c.action_width() <= 16;
      if (!small) return;
      std::unique_ptr<NoiseSource<double>> noise;
      if (in.noise) noise = std::make_unique<TensorNoise<double>>(*in.noise, in.B, c.latent_dim);
      else noise = std::make_unique<PhiloxNoise<double>>(0);
      rollout(m, in.z0, in.actions, in.rw0, *noise);
    });
    read_loss_inputs(in_file, m.config(), "inputs");
  });
}

// Every target by name, for the regression test and scripts/fuzz.sh's list.
inline const std::map<std::string, std::function<void(const uint8_t*, size_t)>>& entries() {
  static const std::map<std::string, std::function<void(const uint8_t*, size_t)>> e = {
      {"safetensors", safetensors}, {"model_config", model_config}, {"loss_config", loss_config},
      {"scheme", scheme},           {"field_spec", field_spec},     {"model_inputs", model_inputs}};
  return e;
}

}  // namespace cwm::fuzz

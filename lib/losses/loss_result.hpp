// The value of a composite loss: every term under its golden name (loss.phase2.<term>,
// loss.diffusion.<term>) plus "total". Diagnostics that are not part of the total (geo_miss,
// chart_accuracy, ...) are terms too; the total says what is optimised.
#pragma once
#include <map>
#include <string>

#include "core/types.hpp"

namespace cwm {

template <class T>
struct LossValues {
  std::map<std::string, T> terms;  // includes "total"
  T total() const { return terms.at("total"); }
  T at(const std::string& name) const {
    auto it = terms.find(name);
    if (it == terms.end()) throw InputError("loss has no term '" + name + "'");
    return it->second;
  }
};

using LossResult = LossValues<double>;

// How SpectralLinear layers treat their power-iteration buffers during a loss evaluation
// (REFERENCE.md 2). Eval: _u is read, never written (the golden vectors and the loss oracle).
// Train: as the reference in training mode, each layer's final power-iteration vector is written
// back into its _u after the call. The world model forms each layer's effective weight once per
// weight update (its attention plans), so "after every call" means once per loss evaluation.
enum class SpectralMode { Eval, Train };

}  // namespace cwm

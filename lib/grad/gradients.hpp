// Gradients of a scalar loss with respect to the world model's trainable weights.
//
// The tensors live in a WorldModelParams<double> of the same layout as the model's own
// parameters, so a backward pass writes dL/dW into the field that holds W (no name lookups on
// the hot path). The trainable set is the golden files' grad.* list: every ParamRole::Weight
// except the query's W_Qv / W_Qzv (present in the state dict, never used because no velocity is
// passed); _u buffers and the curl triangle indices are not trainable.
//
// visit_trainable() walks the trainable tensors of a parameter set in visit_params order;
// Gradients::visit() walks the gradient tensors in the same order, so an optimiser can zip the two.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "model/config.hpp"
#include "model/params.hpp"

namespace cwm {

// Whether a state-dict tensor is trained (and has a grad.* entry in the golden files).
bool is_trainable(const std::string& name, ParamRole role);

template <class T>
using TrainableVisitor = std::function<void(const std::string& name, Mat<T>& m, const std::vector<int64_t>& shape)>;

template <class T>
void visit_trainable(WorldModelParams<T>& w, const ModelConfig& c, const TrainableVisitor<T>& f) {
  visit_params<T>(w, c, [&](const std::string& name, Mat<T>& m, const std::vector<int64_t>& shape, ParamRole role) {
    if (is_trainable(name, role)) f(name, m, shape);
  });
}

class Gradients {
 public:
  Gradients() = default;
  // Zero gradients shaped like the trainable tensors of `like` (non-trainable entries stay empty).
  Gradients(const ModelConfig& c, const WorldModelParams<double>& like);

  const ModelConfig& config() const { return cfg_; }
  // The gradient tensors in the parameters' own layout (what backward passes accumulate into).
  WorldModelParams<double>& tensors() { return g_; }
  const WorldModelParams<double>& tensors() const { return g_; }

  // Trainable gradient tensors with their state-dict names, in visit_params order.
  void visit(const TrainableVisitor<double>& f);
  std::vector<std::string> names() const;
  // The gradient of one named weight (InputError for an unknown or non-trainable name).
  const Mat<double>& at(const std::string& name) const;

  void set_zero();
  double squared_norm() const;
  void scale(double s);
  // this += s * other (same configuration).
  void add(const Gradients& other, double s = 1.0);

 private:
  ModelConfig cfg_;
  WorldModelParams<double> g_;
};

}  // namespace cwm

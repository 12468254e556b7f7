// The world model's learned heads as a force field at fixed chart weights rw [B, K] and action
// a [B, A]: force = potential-net force head, control = control field, phi = Phi_eff,
// curl = the value-curl field. Setting a new context invalidates nothing by itself: the caller's
// Stepper must be invalidated (see integrators/schemes/stepper.hpp).
#pragma once
#include "integrators/fields/field.hpp"
#include "model/world_model.hpp"

namespace cwm {

template <class T>
class WorldModelField final : public Field<T> {
 public:
  explicit WorldModelField(const WorldModel<T>& m) : m_(m) {}
  void set_context(Mat<T> rw, Mat<T> action) {
    rw_ = std::move(rw);
    a_ = std::move(action);
  }
  const Mat<T>& rw() const { return rw_; }
  const Mat<T>& action() const { return a_; }

  int dim() const override { return m_.config().latent_dim; }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override {
    const Mat<T> q = nn::query_features(z);  // shared by the three attentions at this z
    m_.potential(z, rw_, out.force, out.phi, &q);
    out.control = m_.control(z, a_, rw_, &q);
  }
  bool has_curl() const override { return m_.config().use_boris; }
  void curl(const Mat<T>& z, Mat<T>& F) const override { F = m_.curl(z, a_); }
  std::string name() const override { return "world-model"; }

 private:
  const WorldModel<T>& m_;
  Mat<T> rw_, a_;
};

}  // namespace cwm

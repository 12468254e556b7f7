// The world model's heads as position fields for the fits: the learned force field is defined
// only together with chart weights rw and an action a, which the fits hold fixed (one row each,
// replicated over whatever batch is evaluated).
//
//   chart weights  uniform (rw_k = 1/K, chart = -1) or one-hot on chart k
//   action         zero unless given: the control field then still depends on z through the
//                  action tokens' positions and the position embeddings
#pragma once
#include "integrators/fields/analytic.hpp"
#include "model/world_model_field.hpp"
#include "integrators/fits/hodge_fit.hpp"
#include "model/world_model.hpp"

namespace cwm::fits {

// One row of chart weights: uniform for chart = -1, else one-hot (InputError outside [-1, K)).
Mat<double> chart_weights_row(int num_charts, int chart);

// The world model at fixed context, as a Field<T> on batches of any size.
template <class T>
class FixedContextModelField final : public Field<T> {
 public:
  FixedContextModelField(const WorldModel<T>& m, Mat<T> rw_row, Mat<T> action_row)
      : m_(m), rw_(std::move(rw_row)), a_(std::move(action_row)) {
    const ModelConfig& c = m.config();
    if (rw_.rows() != 1 || rw_.cols() != c.num_charts || a_.rows() != 1 || a_.cols() != c.action_width())
      throw InputError("model field: chart weights must be [1, " + std::to_string(c.num_charts) +
                       "] and the action [1, " + std::to_string(c.action_width()) + "]");
  }
  int dim() const override { return m_.config().latent_dim; }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override {
    fields::check_field_input(*this, z.cols());
    WorldModelField<T> f(m_);
    f.set_context(rw_.replicate(z.rows(), 1), a_.replicate(z.rows(), 1));
    f.evaluate(z, out);
  }
  bool has_curl() const override { return m_.config().use_boris; }
  void curl(const Mat<T>& z, Mat<T>& F) const override { F = m_.curl(z, a_.replicate(z.rows(), 1)); }
  std::string name() const override { return "world-model"; }
  const Mat<T>& rw() const { return rw_; }
  const Mat<T>& action() const { return a_; }

 private:
  const WorldModel<T>& m_;
  Mat<T> rw_, a_;
};

// f - alpha dU: a field with the analytic hyperbolic drive of the potential net taken out, which
// leaves the learned heads (1 - alpha) v_force + gamma_risk psi_force of the force head.
VectorField without_drive(VectorField f, int dim, double alpha);

}  // namespace cwm::fits

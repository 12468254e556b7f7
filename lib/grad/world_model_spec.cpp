// The `world-model` field factory (world_model_spec.hpp).
#include "grad/world_model_spec.hpp"

#include <memory>

#include "grad/exact_force.hpp"
#include "integrators/fields/field_spec.hpp"
#include "model/world_model_field.hpp"
#include "model/model_io.hpp"

namespace cwm::fields {
namespace {

// A WorldModelField that owns its model and builds the fixed context for whatever batch it is
// evaluated on. With `exact` (double only) the force is exact_force_terms' gradient of phi.
template <class T>
class OwnedWorldModelField final : public Field<T> {
 public:
  OwnedWorldModelField(std::shared_ptr<const WorldModel<T>> m, RowVec<T> rw, RowVec<T> action, std::string name,
                       bool exact = false)
      : m_(std::move(m)), rw_(std::move(rw)), a_(std::move(action)), name_(std::move(name)), exact_(exact) {
    if constexpr (std::is_same_v<T, double>)
      if (exact_) plans_ = std::make_shared<const grad::ModelPlans>(grad::form_plans(m_->config(), m_->params()));
  }

  int dim() const override { return m_->config().latent_dim; }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override {
    check_field_input(*this, z.cols());
    if constexpr (std::is_same_v<T, double>) {
      if (exact_) {
        const Mat<T> rw = rw_.replicate(z.rows(), 1);
        ForceTerms<double> t = grad::exact_force_terms(*m_, *plans_, z, rw);
        out.force = std::move(t.force), out.phi = std::move(t.phi);
        out.control = m_->control(z, Mat<T>(a_.replicate(z.rows(), 1)), rw);
        return;
      }
    }
    at(z).evaluate(z, out);
  }
  bool has_curl() const override { return m_->config().use_boris; }
  void curl(const Mat<T>& z, Mat<T>& F) const override {
    check_field_input(*this, z.cols());
    at(z).curl(z, F);
  }
  std::string name() const override { return name_; }

 private:
  WorldModelField<T> at(const Mat<T>& z) const {
    WorldModelField<T> f(*m_);
    f.set_context(rw_.replicate(z.rows(), 1), a_.replicate(z.rows(), 1));
    return f;
  }
  std::shared_ptr<const WorldModel<T>> m_;
  RowVec<T> rw_, a_;
  std::string name_;
  bool exact_ = false;
  std::shared_ptr<const grad::ModelPlans> plans_;  // exact: the plans of m_ (pointing into it)
};

template <class T>
std::shared_ptr<const WorldModel<T>> load_as(const std::string& path, const std::string& version) {
  const WorldModel<double> md =
      load_world_model(path, "", version.empty() ? std::nullopt
                                                 : std::optional<ReferenceVersion>(parse_reference_version(version, "field 'world-model' version")));
  if constexpr (std::is_same_v<T, double>) {
    return std::make_shared<const WorldModel<double>>(md);
  } else {
    return std::make_shared<const WorldModel<T>>(md.config(), cast_params<T>(md.params(), md.config()));
  }
}

}  // namespace

template <class T>
void install_world_model_field(const std::string& default_weights, const std::string& default_version) {
  field_registry<T>()["world-model"] = [default_weights, default_version](FieldParams& p, int dim) -> std::unique_ptr<Field<T>> {
    const std::string weights = p.text("weights", default_weights);
    const int chart = p.integer("chart", -1);
    const double action = p.number("action", 0.0);
    const std::string force = p.text("force", "direct"), version = p.text("version", default_version);
    if (force != "direct" && force != "exact")
      throw InputError("field 'world-model': force=" + force + " is not direct or exact");
    const bool exact = force == "exact";
    if (exact && !std::is_same_v<T, double>) throw InputError("field 'world-model': force=exact is computed in double only");
    if (weights.empty())
      throw InputError("field 'world-model' needs weights: pass --weights FILE (or world-model:weights=FILE)");
    const auto m = load_as<T>(weights, version);
    const ModelConfig& c = m->config();
    if (dim != c.latent_dim)
      throw InputError("field 'world-model': the weights " + weights + " have latent_dim " +
                       std::to_string(c.latent_dim) + ", the field was asked for dimension " + std::to_string(dim));
    if (chart < -1 || chart >= c.num_charts)
      throw InputError("field 'world-model': chart=" + std::to_string(chart) + " is not in [0, " +
                       std::to_string(c.num_charts) + ")");
    RowVec<T> rw = RowVec<T>::Constant(c.num_charts, T(1.0 / c.num_charts));
    if (chart >= 0) rw.setZero(), rw(chart) = T(1);
    const RowVec<T> a = RowVec<T>::Constant(c.action_width(), T(action));
    // A spec that remakes the field (the weights apart); the default chart weights are uniform.
    const std::string name = "world-model:" + (chart >= 0 ? "chart=" + std::to_string(chart) + "," : std::string()) +
                             "action=" + format_param(action) + (exact ? ",force=exact" : "");
    return std::make_unique<OwnedWorldModelField<T>>(m, rw, a, name, exact);
  };
}

template void install_world_model_field<double>(const std::string&, const std::string&);
template void install_world_model_field<float>(const std::string&, const std::string&);

int world_model_latent_dim(const std::string& weights_path) {
  const io::File f = io::read(weights_path);
  return config_from_metadata(f, weights_path).latent_dim;
}

bool spec_uses_world_model(const std::string& spec) {
  for (const FieldTerm& t : parse_field_spec(spec))
    if (t.name == "world-model") return true;
  return false;
}

}  // namespace cwm::fields

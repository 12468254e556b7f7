// Named fit targets and the fit's summary and output file (hodge_target.hpp).
#include "integrators/fits/hodge_target.hpp"

#include <nlohmann/json.hpp>

#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/fits/test_fields.hpp"
#include "model/model_io.hpp"

namespace cwm::fits {

HodgeTarget make_hodge_target(const HodgeTargetSpec& spec) {
  register_test_fields<double>();
  if (spec.part != "force" && spec.part != "kick" && spec.part != "learned" && spec.part != "exact")
    throw InputError("field part '" + spec.part + "': expected force, kick, learned or exact");
  HodgeTarget t;
  t.spec = spec;
  if (spec.field == "world-model") {
    if (spec.weights.empty()) throw InputError("field 'world-model' needs a weights file");
    const std::optional<ReferenceVersion> version =
        spec.reference_version.empty() ? std::nullopt
                                       : std::optional<ReferenceVersion>(parse_reference_version(spec.reference_version, "--reference-version"));
    t.model = std::make_unique<WorldModel<double>>(load_world_model(spec.weights, "", version));
    const ModelConfig& c = t.model->config();
    t.dim = c.latent_dim;
    if (spec.part == "exact") {  // the field variant world-model:force=exact at the same context (action 0)
      fields::install_world_model_field<double>(spec.weights, spec.reference_version);
      t.field = fields::make_field<double>(
          "world-model:force=exact" + (spec.chart >= 0 ? ",chart=" + std::to_string(spec.chart) : std::string()), t.dim);
    } else {
      t.field = std::make_unique<FixedContextModelField<double>>(*t.model, chart_weights_row(c.num_charts, spec.chart),
                                                                 Mat<double>::Zero(1, c.action_width()));
    }
    const FieldPart base = spec.part == "kick" ? FieldPart::Kick : FieldPart::Force;
    t.f = field_part(*t.field, base);
    if (spec.part == "learned") t.f = without_drive(t.f, t.dim, c.alpha_potential);
    t.label = "world-model[" + spec.part + ", " +
              (spec.chart < 0 ? std::string("uniform charts") : "chart " + std::to_string(spec.chart)) + "] (" +
              spec.weights + ")";
    return t;
  }
  if (spec.field.find("world-model") != std::string::npos)
    throw InputError("field spec '" + spec.field + "': world-model can only be fitted on its own, not in a sum");
  if (spec.part == "learned") throw InputError("field part 'learned' exists only for the world-model field");
  if (!spec.weights.empty()) throw InputError("--weights is only used with --field world-model");
  t.dim = spec.dim;
  t.field = fields::make_field<double>(spec.field, spec.dim);
  t.f = field_part(*t.field, parse_field_part(spec.part));
  t.label = t.field->name() + " [" + spec.part + "]";
  return t;
}

ConservativityDefect target_defect(const HodgeTarget& t, const Mat<double>& z) {
  if (!t.model) throw std::logic_error("target_defect: not a world-model target");
  return conservativity_defect(*t.model, z, chart_weights_row(t.model->config().num_charts, t.spec.chart),
                               t.spec.part == "exact");
}

namespace {
nlohmann::json fractions_json(const HodgeFractions& f) {
  return {{"conservative", f.conservative}, {"solenoidal", f.solenoidal}, {"residual", f.residual},
          {"field_rms", f.field_rms}, {"sum_of_squares", f.sum_of_squares()}};
}
}  // namespace

nlohmann::json fit_summary(const HodgeFitResult& r, const ConservativityDefect* defect) {
  const HodgeBasis& b = r.basis;
  nlohmann::json j = {
      {"basis",
       {{"description", b.describe()}, {"dim", b.dim()}, {"radius", b.radius()}, {"boundary", boundary_name(b.boundary())},
        {"phi_degree", b.phi_degree()}, {"curl_degree", b.curl_degree()}, {"phi_terms", b.phi_size()},
        {"curl_terms", b.curl_size()}}},
      {"fit", fractions_json(r.fit)},
      {"holdout", fractions_json(r.holdout)},
      {"cost",
       {{"samples", r.z.rows()}, {"residuals", r.residuals}, {"parameters", r.parameters},
        {"nonzeros_per_row", r.nonzeros_per_row},
        {"linear_solver", r.linear_solver}, {"iterations", r.iterations}, {"seconds_total", r.seconds_total},
        {"seconds_jacobian", r.seconds_jacobian}, {"seconds_linear_solver", r.seconds_linear_solver},
        {"initial_cost", r.initial_cost}, {"final_cost", r.final_cost}, {"converged", r.converged},
        {"termination", r.termination}}}};
  if (defect)
    j["conservativity_defect"] = {{"defect", defect->defect}, {"defect_learned", defect->defect_learned},
                                  {"force_rms", defect->force_rms}, {"learned_rms", defect->learned_rms},
                                  {"mismatch_rms", defect->mismatch_rms}, {"samples", defect->samples}};
  return j;
}

io::File fit_file(const HodgeFitResult& r, const HodgeTarget& t, const ConservativityDefect* defect) {
  const int64_t N = r.z.rows(), D = r.z.cols();
  Mat<double> grad, sol;
  r.basis.evaluate(r.z, r.phi_coef, r.curl_coef, grad, sol);
  io::File f;
  f.tensors["phi_coefficients"] = io::from_matrix(Mat<double>(r.phi_coef.transpose()), {int64_t(r.phi_coef.size())});
  f.tensors["curl_coefficients"] = io::from_matrix(Mat<double>(r.curl_coef.transpose()), {int64_t(r.curl_coef.size())});
  f.tensors["samples.z"] = io::from_matrix(r.z, {N, D});
  f.tensors["samples.field"] = io::from_matrix(r.f, {N, D});
  f.tensors["samples.conservative"] = io::from_matrix(grad, {N, D});
  f.tensors["samples.solenoidal"] = io::from_matrix(sol, {N, D});
  f.tensors["samples.residual"] = io::from_matrix(Mat<double>(r.f - grad - sol), {N, D});
  f.metadata["hodge_fit"] = fit_summary(r, defect).dump();
  f.metadata["target"] = t.label;
  f.metadata["layout"] =
      "phi_coefficients follow MonomialSet order (graded); curl_coefficients are pair-major: index q * K + k for "
      "pair q of the strict upper triangle in row-major order and stream monomial k";
  return f;
}

}  // namespace cwm::fits

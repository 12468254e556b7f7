// cwm compare: the numerical analyst's comparison of splittings on one field.
//
//   cwm compare BAOAB "B A O A B" --field harmonic:omega=2 --out-dir cmp/
//
// For every SCHEME (a preset name or a scheme string; --rotation/--drift/--kick/--metric-factors
// override the variants as in `cwm simulate`) it measures what the studies measure, with the
// studies' own functions (studies/common/scheme_comparison.hpp): strong order against the
// SUNDIALS reference, energy envelope at gamma = 0, sampling bias at --h, the largest stable h,
// field evaluations per step and CPU ns per particle-step. It prints a table and writes, under
// --out-dir, compare.csv (one row per scheme), work_precision.csv (one row per scheme and h),
// energy.csv, stability.csv and the work-precision diagrams (error against field evaluations and
// against CPU time, one series per scheme, as DiffEqDevTools' WorkPrecisionSet draws them).
// Every input is checked before anything is computed or written; the files reach --out-dir only
// when all of them are complete (studies/common/output_dir.hpp).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <system_error>
#include <tuple>

#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "distributed/communicator.hpp"
#include "common/csv.hpp"
#include "common/figure.hpp"
#include "common/output_dir.hpp"
#include "common/rank_session.hpp"
#include "common/scheme_comparison.hpp"
#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace cwm::cli {

namespace {

namespace fs = std::filesystem;
using namespace cwm::study;

struct CompareOptions {
  SchemeOptions selection;  // the positional schemes and the variant overrides
  std::string field, weights, reference_version, model = "hamiltonian";
  fs::path out_dir;
  int dim = 0, threads = 1;
  bool quick = false;
  std::uint64_t seed = 7;
  CompareSettings s;
};

void validate(CompareOptions& o) {
  if (o.quick) {
    // The convergence study's --quick sizes, and short energy, sampling and stability runs.
    o.s.k_max = std::min(o.s.k_max, 7), o.s.batch = 4, o.s.rtol = 1e-10, o.s.atol = 1e-11, o.s.fit_h_max = 0.25;
    o.s.energy_steps = 2000, o.s.replicas = 4, o.s.burn = 200, o.s.steps = 2000, o.s.stab_t = 5, o.s.bisections = 3;
  }
  auto positive = [](double v, const std::string& flag) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(flag + " must be positive and finite, got " + format_double(v));
  };
  positive(o.s.h, "--h");
  positive(o.s.t_end, "--t-end");
  positive(o.s.energy_h, "--energy-h");
  if (!(o.s.gamma >= 0) || !std::isfinite(o.s.gamma)) throw InputError("--gamma must be >= 0, got " + format_double(o.s.gamma));
  if (!std::isfinite(o.s.beta_curl)) throw InputError("--beta-curl must be finite");
  if (o.s.k_max < o.s.k_min + 2)
    throw InputError("--k-max must be at least " + std::to_string(o.s.k_min + 2) + " (three step sizes), got " +
                     std::to_string(o.s.k_max));
  o.s.model = reference::parse_model_kind(o.model);
}

// The table's text: one line per scheme, columns padded to their widest cell.
void print_table(const std::vector<SchemeComparison>& rows, const CompareSettings& s, std::ostream& os) {
  std::vector<std::vector<std::string>> cells = {{"scheme", "strong order (vs " + rows.front().strong.system + ")",
                                                  "window h", "halving orders", "error constant",
                                                  "energy (gamma = 0, h = " + format_significant(s.energy_h) + ")",
                                                  "<x^2> bias at h = " + format_significant(s.h) + " [95% CI]",
                                                  "T_kin [95% CI]", "T_conf [95% CI]", "largest stable h",
                                                  "evals/step", "CPU ns/particle-step (measured)"}};
  auto ci = [](const MeanInterval& m) {
    if (std::isnan(m.mean)) return std::string("-");
    return format_with_error(m.mean, m.se) + " [" + format_significant(m.lo, 3) + ", " + format_significant(m.hi, 3) + "]";
  };
  for (const SchemeComparison& r : rows) {
    std::string halvings;
    for (std::size_t j = 1; j < r.strong.halving.size(); ++j) {
      if (j > 1) halvings += ' ';
      halvings += format_significant(r.strong.halving[j], 3);
    }
    const bool fit = r.strong.consistent;
    cells.push_back({r.scheme.label, r.strong.verdict,
                     std::isnan(r.strong.window_h_max) ? "-"
                                                       : format_significant(r.strong.window_h_min, 3) + ".." +
                                                             format_significant(r.strong.window_h_max, 3),
                     halvings, fit ? format_significant(r.strong.constant, 3) : "-", r.energy_verdict,
                     r.sampling.stable ? ci(r.sampling.x2_bias) : r.sampling.verdict,
                     r.sampling.stable ? ci(r.sampling.kinetic_T) : "-", r.sampling.stable ? ci(r.sampling.config_T) : "-",
                     r.stability_verdict,
                     format_significant(r.force_evals_per_step, 3) + " + " + format_significant(r.curl_evals_per_step, 3) + " curl",
                     format_significant(r.cpu_ns_per_particle_step, 3)});
  }
  // Widths in code points: the table holds "±".
  auto width = [](const std::string& t) {
    std::size_t n = 0;
    for (unsigned char c : t) n += (c & 0xC0) != 0x80;
    return n;
  };
  std::vector<std::size_t> w(cells.front().size(), 0);
  for (const auto& row : cells)
    for (std::size_t c = 0; c < row.size(); ++c) w[c] = std::max(w[c], width(row[c]));
  for (const auto& row : cells) {
    for (std::size_t c = 0; c < row.size(); ++c)
      os << row[c] << (c + 1 < row.size() ? std::string(w[c] - width(row[c]) + 2, ' ') : "");
    os << '\n';
  }
}

void write_outputs(const std::vector<SchemeComparison>& rows, const CompareOptions& o, const Field<double>& field,
                   OutputDir& out) {
  nlohmann::json config = o.s.json();
  config["field"] = field.name();
  config["dim"] = field.dim();
  nlohmann::json schemes = nlohmann::json::array();
  for (const SchemeComparison& r : rows)
    schemes.push_back({{"scheme", r.scheme.label}, {"text", scheme_text(r.scheme.scheme)},
                       {"rotation", to_string(r.scheme.variants.rotation)}, {"drift", to_string(r.scheme.variants.drift)},
                       {"kick", to_string(r.scheme.variants.kick)}, {"factors", to_string(r.scheme.variants.factors)}});
  config["schemes"] = schemes;
  if (fields::spec_uses_world_model(o.field)) config["weights"] = o.weights;
  CsvHeader header = make_header("compare", o.seed, config);
  header.extra.push_back({"stability", rows.front().stability.method});
  header.extra.push_back({"cpu", "cpu_seconds and cpu_ns_per_particle_step are measured (thread CPU clock) and vary "
                                  "from run to run; every other column is a function of the configuration and seed"});

  CsvWriter c(out.path("compare.csv"), header,
              {"series", "scheme", "text", "rotation", "drift", "kick", "factors", "system", "order", "order_se",
               "fit_points", "window_h_min", "window_h_max", "error_constant", "order_verdict", "reference_floor",
               "energy_envelope", "growth_exponent", "growth_se", "energy_verdict", "x2_exact", "x2_bias", "x2_bias_lo",
               "x2_bias_hi", "kinetic_T", "kinetic_T_lo", "kinetic_T_hi", "config_T", "config_T_lo", "config_T_hi",
               "replicas", "sampling_verdict", "largest_stable_h", "first_unstable_h", "stability_verdict",
               "force_evals_per_step", "curl_evals_per_step", "cpu_ns_per_particle_step"});
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SchemeComparison& r = rows[i];
    const SamplingResult& sm = r.sampling;
    c.row({"s" + std::to_string(i + 1), r.scheme.label, scheme_text(r.scheme.scheme), to_string(r.scheme.variants.rotation),
           to_string(r.scheme.variants.drift), to_string(r.scheme.variants.kick), to_string(r.scheme.variants.factors),
           r.strong.system, r.strong.fit.slope, r.strong.fit.slope_se, Index(r.strong.fit.points), r.strong.window_h_min,
           r.strong.window_h_max, r.strong.constant, r.strong.verdict, r.strong.floor, r.energy.envelope_final,
           r.energy.growth, r.energy.growth_se, r.energy_verdict, sm.x2_exact, sm.x2_bias.mean, sm.x2_bias.lo,
           sm.x2_bias.hi, sm.kinetic_T.mean, sm.kinetic_T.lo, sm.kinetic_T.hi, sm.config_T.mean, sm.config_T.lo,
           sm.config_T.hi, Index(sm.x2_bias.n), sm.verdict, r.stability.largest_stable, r.stability.first_unstable,
           r.stability_verdict, r.force_evals_per_step, r.curl_evals_per_step, r.cpu_ns_per_particle_step});
  }
  c.close();

  // The work-precision points; `plotted` marks the rows a log-log plot can show.
  CsvWriter w(out.path("work_precision.csv"), header,
              {"series", "scheme", "k", "h", "steps", "error", "halving_order", "field_evals", "cpu_seconds", "plotted"});
  std::vector<bool> has_points(rows.size(), false);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const StrongResult& s = rows[i].strong;
    for (std::size_t j = 0; j < s.h.size(); ++j) {
      const bool plotted = std::isfinite(s.error[j]) && s.error[j] > 0 && s.cpu_seconds[j] > 0;
      has_points[i] = has_points[i] || plotted;
      w.row({"s" + std::to_string(i + 1), rows[i].scheme.label, Index(o.s.k_min + int(j)), s.h[j], s.steps[j], s.error[j],
             s.halving[j], s.field_evals[j], s.cpu_seconds[j], Index(plotted)});
    }
  }
  w.close();

  CsvWriter e(out.path("energy.csv"), header, {"series", "scheme", "step", "t", "envelope", "error_max", "r_max"});
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const EnergyTrace& t = rows[i].energy;
    for (std::size_t j = 0; j < t.step.size(); ++j)
      e.row({"s" + std::to_string(i + 1), rows[i].scheme.label, Index(t.step[j]), double(t.step[j]) * o.s.energy_h,
             t.envelope[j], t.err_max[j], t.r_max[j]});
  }
  e.close();

  CsvWriter st(out.path("stability.csv"), header, {"series", "scheme", "h", "stable"});
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[i].stability.tried.size(); ++j)
      st.row({"s" + std::to_string(i + 1), rows[i].scheme.label, rows[i].stability.tried[j], bool(rows[i].stability.stable[j])});
  st.close();

  // Work-precision diagrams: error on x, cost on y (WorkPrecisionSet's axes), one series per scheme.
  const std::string conditions = field.name() + ", t_end " + format_significant(o.s.t_end) + ", gamma " +
                                 format_significant(o.s.gamma) + ", T = 0, vs " + rows.front().strong.system;
  const fs::path wp = out.path("work_precision.csv");
  for (const auto& [stem, column, label, unit] :
       {std::tuple<std::string, std::string, std::string, std::string>{"work_precision_evals", "field_evals",
                                                                      "field evaluations per trajectory", ""},
        {"work_precision_cpu", "cpu_seconds", "CPU time of the run (measured)", "s"}}) {
    Figure f;
    f.title = "work-precision: " + conditions;
    f.x = {"error max_b |z_h(t_end) - z_ref(t_end)|", "", true};
    f.y = {label, unit, true};
    f.key = "top right";
    f.distinct_markers = true;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (has_points[i])
        f.series.push_back({wp, "error", column, {{"series", "s" + std::to_string(i + 1)}, {"plotted", "1"}}, "",
                            rows[i].scheme.label, Style::linespoints});
    if (!f.series.empty()) render(f, out.path(stem));
  }
  Figure f;
  f.title = "energy error envelope, gamma = 0, h = " + format_significant(o.s.energy_h) + ": " + field.name();
  f.x = {"time t", "", true};
  f.y = {"max_b max_{s <= t} |H(s) - H(0)|", "", true};
  f.distinct_markers = true;
  const fs::path ep = out.path("energy.csv");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const EnergyTrace& t = rows[i].energy;
    if (!t.envelope.empty() && std::isfinite(t.envelope_final) && t.envelope.front() > 0)
      f.series.push_back({ep, "t", "envelope", {{"series", "s" + std::to_string(i + 1)}}, "", rows[i].scheme.label,
                          Style::lines});
  }
  if (!f.series.empty()) render(f, out.path("energy_envelope"));
}

// Creates --out-dir's staging directory, naming the flag when that is impossible.
std::unique_ptr<OutputDir> open_out_dir(const fs::path& dir) {
  try {
    return std::make_unique<OutputDir>(dir);
  } catch (const std::exception& e) {
    throw InputError("--out-dir " + dir.string() + ": cannot write there (" + e.what() + ")");
  }
}

int run_compare_here(CompareOptions& o) {
  validate(o);
  const std::vector<ComparedScheme> schemes = resolve_schemes(o.selection);
  fields::install_world_model_field<double>(o.weights, o.reference_version);
  int D = o.dim;
  if (D == 0 && !o.weights.empty() && fields::spec_uses_world_model(o.field)) D = fields::world_model_latent_dim(o.weights);
  if (D == 0) D = 4;  // the convergence study's analytic-field dimension
  const auto field = fields::make_field<double>(o.field, D);

  const bool existed = fs::exists(o.out_dir);
  auto out = open_out_dir(o.out_dir);
  try {
    const std::vector<SchemeComparison> rows = compare_schemes(schemes, *field, o.s, o.seed, o.threads);
    write_outputs(rows, o, *field, *out);
    print_table(rows, o.s, std::cout);
    for (const std::string& name : out->commit()) std::cout << (o.out_dir / name).string() << '\n';
  } catch (...) {
    out.reset();  // discards the staged files
    std::error_code ec;
    if (!existed) fs::remove(o.out_dir, ec);  // only if empty: a directory this run created
    throw;
  }
  return 0;
}

// Under mpirun every rank runs the comparison with its share of the schemes (compare_schemes
// distributes them); rank 0 alone writes and prints. An error on one rank ends all of them, as
// the others may be waiting for its results.
int run_compare(CompareOptions& o) {
  int no_argc = 0;
  char** no_argv = nullptr;
  const study::RankSession ranks(no_argc, no_argv);
  try {
    return run_compare_here(o);
  } catch (const std::exception& e) {
    if (dist::size() == 1) throw;
    std::cerr << "cwm: error (rank " << dist::rank() << "): " << e.what() << std::endl;
    dist::abort_all(1);
  }
}

std::function<int()> add_compare(CLI::App& app) {
  auto o = std::make_shared<CompareOptions>();
  auto* s = app.add_subcommand("compare",
                               "Compare splittings on one field: strong order, energy envelope, sampling bias, "
                               "largest stable h, cost, work-precision diagrams");
  s->add_option("schemes", o->selection.schemes, "preset names or scheme strings (see `cwm schemes`)")->required();
  s->add_option("--field", o->field, "field spec, e.g. harmonic:omega=2 or world-model")->required();
  s->add_option("--model", o->model, "continuous model of the strong-error reference: hamiltonian (default) or stated");
  s->add_option("--weights", o->weights, "world-model weights (safetensors)");
  add_reference_version_option(s, o->reference_version);
  s->add_option("--out-dir", o->out_dir, "directory for the CSV files and figures")->required();
  add_variant_overrides(*s, o->selection);
  s->add_option("--dim", o->dim, "dimension D of an analytic field (default 4; the world model's is its latent_dim)")
      ->check(CLI::Range(1, 1024));
  s->add_option("--h", o->s.h, "step of the sampling measurement (default 0.1)");
  s->add_option("--gamma", o->s.gamma, "friction of the strong-order runs (default 1)");
  s->add_option("--beta-curl", o->s.beta_curl, "curl coupling beta (default 1)");
  s->add_option("--t-end", o->s.t_end, "final time of the strong-order runs (default 1)");
  s->add_option("--k-max", o->s.k_max, "finest step 2^-k of the strong-order runs (default 10)")->check(CLI::Range(4, 16));
  s->add_option("--energy-h", o->s.energy_h, "step of the energy run (default 0.05)");
  s->add_option("--energy-steps", o->s.energy_steps, "steps of the energy run (default 20000)")->check(CLI::Range(10L, 100000000L));
  s->add_option("--replicas", o->s.replicas, "sampling replicas (default 16)")->check(CLI::Range(2, 10000));
  s->add_option("--seed", o->seed, "seed of the start states and the sampling noise (default 7)");
  s->add_option("--threads", o->threads, "threads (default 1; no number but the CPU times depends on it)")
      ->check(CLI::Range(1, 256));
  s->add_flag("--quick", o->quick, "small sizes (smoke runs): k_max 7, short energy, sampling and stability runs");
  return [o] { return run_compare(*o); };
}

const bool registered = register_command(250, add_compare);
}  // namespace

}  // namespace cwm::cli

#include "common/training_runs.hpp"

#include <algorithm>
#include <cmath>

#include "core/types.hpp"

namespace cwm::study {

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kManifestColumns = {"run",  "config", "d_model", "rotation", "temperature", "w_curl",
                                                   "seed", "epochs", "steps",   "eval_every", "weights"};

double number(const CsvTable& t, size_t r, const std::string& col, const std::string& what) {
  double v = 0;
  if (!parse_double(t.cell(r, col), v) || !std::isfinite(v))
    throw InputError(what + " row " + std::to_string(r + 1) + ": " + col + " = \"" + t.cell(r, col) +
                     "\" is not a finite number");
  return v;
}

long integer(const CsvTable& t, size_t r, const std::string& col, const std::string& what) {
  const double v = number(t, r, col, what);
  if (v != std::floor(v)) throw InputError(what + " row " + std::to_string(r + 1) + ": " + col + " is not an integer");
  return long(v);
}

void require_columns(const CsvTable& t, const std::vector<std::string>& cols, const std::string& what) {
  for (const auto& c : cols)
    if (!t.has_column(c)) throw InputError(what + " has no column " + c);
}

CsvTable read_existing(const fs::path& p, const std::string& hint) {
  if (!fs::exists(p)) throw InputError("no file " + p.string() + hint);
  return CsvTable::read(p);
}

// Steps increase strictly; every cell of a numeric column is a number (nan allowed: a loss term
// that is not defined at a step stays visible as nan instead of being invented).
void validate_eval_log(const CsvTable& t, const std::vector<std::string>& required, const std::string& what) {
  std::vector<std::string> cols = {"step", "epoch"};
  cols.insert(cols.end(), required.begin(), required.end());
  require_columns(t, cols, what);
  if (t.rows() == 0) throw InputError(what + " has no rows");
  long last = -1;
  for (size_t r = 0; r < t.rows(); ++r) {
    const long s = integer(t, r, "step", what);
    if (s <= last) throw InputError(what + " row " + std::to_string(r + 1) + ": step " + std::to_string(s) +
                                    " does not increase");
    last = s;
    for (const auto& c : t.columns()) {
      double v = 0;
      if (!parse_double(t.cell(r, c), v))
        throw InputError(what + " row " + std::to_string(r + 1) + ": " + c + " = \"" + t.cell(r, c) +
                         "\" is not a number");
    }
  }
}

}  // namespace

std::vector<TrainingRun> read_training_runs(const fs::path& runs_dir, const std::vector<std::string>& eval_columns) {
  const fs::path manifest = runs_dir / "manifest.csv";
  const CsvTable m = read_existing(manifest, " (the learned_curl training sweep: scripts/train-learned-curl.sh)");
  const std::string mw = manifest.string();
  require_columns(m, kManifestColumns, mw);
  if (m.rows() == 0) throw InputError(mw + " lists no runs");
  std::vector<TrainingRun> runs;
  for (size_t r = 0; r < m.rows(); ++r) {
    TrainingRun t;
    t.run = m.cell(r, "run"), t.config = m.cell(r, "config"), t.rotation = m.cell(r, "rotation");
    t.weights = m.cell(r, "weights");
    if (t.run.empty() || t.config.empty()) throw InputError(mw + " row " + std::to_string(r + 1) + ": empty run or config");
    for (const auto& other : runs)
      if (other.run == t.run) throw InputError(mw + ": run " + t.run + " is listed twice");
    t.d_model = int(integer(m, r, "d_model", mw)), t.seed = int(integer(m, r, "seed", mw));
    t.epochs = int(integer(m, r, "epochs", mw));
    t.temperature = number(m, r, "temperature", mw), t.w_curl = number(m, r, "w_curl", mw);
    t.steps = integer(m, r, "steps", mw), t.eval_every = integer(m, r, "eval_every", mw);
    const fs::path eval = runs_dir / (t.run + ".eval.csv"), train = runs_dir / (t.run + ".train.csv");
    t.eval = read_existing(eval, " (listed in " + mw + ")");
    validate_eval_log(t.eval, eval_columns, eval.string());
    t.train = read_existing(train, " (listed in " + mw + ")");
    require_columns(t.train, {"epoch", "steps"}, train.string());
    runs.push_back(std::move(t));
  }
  return runs;
}

std::vector<std::string> run_configs(const std::vector<TrainingRun>& runs) {
  std::vector<std::string> out;
  for (const auto& r : runs)
    if (std::find(out.begin(), out.end(), r.config) == out.end()) out.push_back(r.config);
  return out;
}

size_t eval_row_at(const TrainingRun& run, long step) {
  const std::vector<double> steps = run.eval.numbers("step");
  for (size_t i = 0; i < steps.size(); ++i)
    if (long(steps[i]) == step) return i;
  throw InputError(run.run + ".eval.csv has no row at step " + std::to_string(step));
}

}  // namespace cwm::study

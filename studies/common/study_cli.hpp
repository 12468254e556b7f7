// The command line every study shares (CLI11): --help, --quick, --out-dir, --seed, --threads,
// plus whatever options the study adds through a hook. An unknown flag or a bad value prints
// one line to stderr and exits with status 2.
#pragma once
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/rank_session.hpp"

namespace cwm::study {

struct StudyOptions {
  std::string study;               // the study's name, e.g. "convergence"
  bool quick = false;              // a small, fast version of the study (smoke runs, CI)
  std::filesystem::path out_dir;   // default <source>/results/<study>
  std::uint64_t seed = 7;
  int threads = 1;                 // default: the hardware's; results must not depend on it
};

using AddOptions = std::function<void(CLI::App&)>;

// Parses the command line. On --help prints the help and returns exit code 0; on an error
// prints "<study>: <message> (see --help)" and returns 2. Otherwise returns the options.
struct ParseResult {
  std::optional<StudyOptions> options;
  int exit_code = 0;
};
ParseResult try_parse_cli(const std::vector<std::string>& args, const std::string& study,
                          const std::string& description, const AddOptions& add_options = {},
                          std::uint64_t default_seed = 7);

// try_parse_cli on argv, exiting the process when the result carries no options.
StudyOptions parse_cli(int argc, char** argv, const std::string& study, const std::string& description,
                       const AddOptions& add_options = {}, std::uint64_t default_seed = 7);

// The shipped default model (io::default_weights_path(): <source>/results/model/
// default.weights.safetensors unless $CWM_DEFAULT_WEIGHTS names another), which every study of
// the world model reads unless --weights names another.
std::filesystem::path shipped_weights();

// Adds --weights FILE, storing into `weights` (set to shipped_weights() if empty).
void add_weights_option(CLI::App& app, std::string& weights);

// The CSV header for this run: study, revision, version, seed, `config` (the study's own
// parameters), and a `# quick:` line when --quick is set, so quick results are recognisable.
// --threads is deliberately absent: it must not change a byte of the output.
CsvHeader make_header(const StudyOptions& options, nlohmann::json config = nlohmann::json::object());

// Runs `body`, turning an escaping exception into "<study>: error: <what>" on stderr and
// exit status 1 (the OutputDir destructor then discards the staged files). Use as
//   int main(int argc, char** argv) { return cwm::study::guarded("convergence", [&] { ... }); }
// Under MPI (more than one rank) an error on any rank ends every rank (dist::abort_all).
int guarded(const std::string& study, const std::function<void()>& body);

}  // namespace cwm::study

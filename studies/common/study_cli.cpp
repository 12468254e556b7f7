#include "common/study_cli.hpp"

#include "core/allocator.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <thread>

#include "common/provenance.hpp"
#include "distributed/communicator.hpp"
#include "io/shipped_model.hpp"

namespace cwm::study {

std::filesystem::path shipped_weights() { return io::default_weights_path(); }

void add_weights_option(CLI::App& app, std::string& weights) {
  if (weights.empty()) weights = shipped_weights().string();
  app.add_option("--weights", weights, "world-model weights (safetensors with config)")->capture_default_str();
}

ParseResult try_parse_cli(const std::vector<std::string>& args, const std::string& study,
                          const std::string& description, const AddOptions& add_options,
                          std::uint64_t default_seed) {
  StudyOptions o;
  o.study = study;
  o.seed = default_seed;
  o.out_dir = source_dir() / "results" / study;
  o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  CLI::App app(description, study);
  app.add_flag("--quick", o.quick, "run a small, fast version of the study");
  app.add_option("--out-dir", o.out_dir, "where the results go")->capture_default_str();
  app.add_option("--seed", o.seed, "base seed of every random draw")->capture_default_str();
  app.add_option("--threads", o.threads, "worker threads (the results do not depend on it)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  if (add_options) add_options(app);

  // CLI11 wants argv order reversed when given a vector (last argument first).
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return {std::nullopt, 0};
  } catch (const CLI::ParseError& e) {
    std::cerr << study << ": " << e.what() << " (see --help)\n";
    return {std::nullopt, 2};
  }
  return {o, 0};
}

StudyOptions parse_cli(int argc, char** argv, const std::string& study, const std::string& description,
                       const AddOptions& add_options, std::uint64_t default_seed) {
  tune_allocator_for_batches();  // every study executable starts here
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  ParseResult r = try_parse_cli(args, study, description, add_options, default_seed);
  if (!r.options) std::exit(r.exit_code);
  return *r.options;
}

CsvHeader make_header(const StudyOptions& options, nlohmann::json config) {
  CsvHeader h = make_header(options.study, options.seed, std::move(config));
  if (options.quick) h.extra.emplace_back("quick", "true");
  return h;
}

int guarded(const std::string& study, const std::function<void()>& body) {
  try {
    body();
    return 0;
  } catch (const std::exception& e) {
    if (dist::size() == 1) {
      std::cerr << study << ": error: " << e.what() << '\n';
      return 1;
    }
    // Under MPI the other ranks may be waiting for this one in a gather: end them all.
    std::cerr << study << ": error (rank " << dist::rank() << "): " << e.what() << std::endl;
    dist::abort_all(1);
  }
}

}  // namespace cwm::study

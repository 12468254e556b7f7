// cwm_paper_macros: results/*/summary.csv -> paper/generated/macros.tex and
// results/*/table_*.csv -> paper/generated/table_<study>_<name>.tex (see
// studies/common/paper_macros.hpp), and results/README.md.in -> results/README.md
// (studies/common/results_readme.hpp). Run by the `paper` target before pdflatex.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "common/paper_macros.hpp"
#include "common/provenance.hpp"
#include "common/results_readme.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  fs::path results = cwm::study::source_dir() / "results";
  fs::path out = cwm::study::source_dir() / "paper" / "generated";
  fs::path readme_template = cwm::study::source_dir() / "results" / "README.md.in";
  fs::path readme = cwm::study::source_dir() / "results" / "README.md";
  bool verbose = false;
  CLI::App app("Generates the paper's number macros and tables from the committed study results.",
               "cwm_paper_macros");
  app.add_option("--results", results, "the results directory (one subdirectory per study)")->capture_default_str();
  app.add_option("--out", out, "where macros.tex and table_*.tex go")->capture_default_str();
  app.add_option("--readme-template", readme_template, "the results README template ({{study.key}} placeholders)")
      ->capture_default_str();
  app.add_option("--readme", readme, "where the expanded results README goes")->capture_default_str();
  app.add_flag("-v,--verbose", verbose, "list every file written or removed");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "cwm_paper_macros: " << e.what() << " (see --help)\n";
    return 2;
  }
  try {
    const auto log = cwm::study::generate_paper_files(results, out);
    if (verbose) {
      for (const auto& p : log.written) std::cout << "wrote " << p.string() << '\n';
      for (const auto& p : log.removed) std::cout << "removed " << p.string() << '\n';
    }
    if (fs::exists(readme_template)) {
      const bool changed = cwm::study::write_results_readme(readme_template, results, readme);
      if (verbose || changed) std::cout << (changed ? "wrote " : "unchanged ") << readme.string() << '\n';
    }
    std::cout << "cwm_paper_macros: " << log.written.size() << " written, " << log.unchanged.size()
              << " unchanged, " << log.removed.size() << " removed in " << out.string() << '\n';
  } catch (const std::exception& e) {
    std::cerr << "cwm_paper_macros: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

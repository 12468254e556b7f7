// results/README.md is generated: its template results/README.md.in quotes every number as a
// placeholder {{study.key}} (or {{study.key:N}} for N significant digits instead of the
// summary's own), which the `paper` target expands from results/<study>/summary.csv. The
// README's findings therefore always state the numbers of the committed runs.
//
// A line that starts with {{per-model}} is repeated once per model of
// <results>/model/models.json, in its order (so a newly listed model gets its row without editing
// the template): in each copy {{model}} is the model's name and a placeholder whose key ends in
// '@' ({{hodge.defect@}}, {{hodge.defect@:2}}) reads that model's key (model_outputs.hpp: the
// default's own key, "defect_torch_d32" for torch-d32).
#pragma once
#include <filesystem>
#include <string>

namespace cwm::study {

// A summary value as Markdown text: numbers as format_number() writes them for the paper
// (1.23e-7, 2.00, 864), "nan"/"inf" as NaN/∞, text verbatim.
std::string markdown_value(const std::string& value_text, int digits);

// Expands every {{study.key}} / {{study.key:N}} of `text` from <results>/<study>/summary.csv.
// Throws cwm::InputError naming the placeholder when a study, key or digit count is unknown or a
// placeholder is unterminated: a stale template fails the build rather than print a wrong number.
std::string expand_results_readme(const std::string& text, const std::filesystem::path& results);

// Expands <template> into <out>, writing only when the text changes; returns whether it did.
bool write_results_readme(const std::filesystem::path& templ, const std::filesystem::path& results,
                          const std::filesystem::path& out);

}  // namespace cwm::study

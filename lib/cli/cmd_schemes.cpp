// cwm schemes: the scheme grammar, the presets with their per-letter total weights and default
// variants, and every sub-step variant. Given scheme strings, checks them instead.
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/commands.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace cwm::cli {

namespace {

std::string totals_with_marks(const Scheme& s) {
  const LetterTotals t = letter_totals(s);
  const std::string odd = inconsistent_letters(t);
  std::string out;
  for (const LetterSpec& l : kLetters) {
    const char c = l.symbol;
    const double v = t.of(c);
    if (v == 0.0) continue;
    if (!out.empty()) out += ", ";
    std::ostringstream os;
    os << c << ' ' << v;
    out += os.str();
    if (odd.find(c) != std::string::npos) out += " (!)";
  }
  return out;
}

std::string variants_text(const SchemeVariants& v) {
  return "rotation " + to_string(v.rotation) + ", drift " + to_string(v.drift) + ", kick " + to_string(v.kick) +
         ", metric factors " + to_string(v.factors);
}

void print_docs(std::ostream& os, const char* title, const std::vector<std::pair<std::string, std::string>>& docs) {
  os << "  " << title << ":\n";
  for (const auto& [name, text] : docs) os << "    " << std::left << std::setw(17) << name << text << "\n";
}

template <class E>
void print_variants(std::ostream& os, const char* title, const VariantTable<E>& table) {
  os << "  " << title << ":\n";
  for (const auto& v : table) os << "    " << std::left << std::setw(17) << v.name << v.doc << "\n";
}

// "  B kick, R rotation, A drift, O thermostat" and the letters that may run backwards.
std::string letters_line() {
  std::string out, backwards;
  for (const LetterSpec& l : kLetters) {
    out += (out.empty() ? "  " : ", ") + std::string(1, l.symbol) + " " + std::string(l.name);
    if (l.negative_weights) backwards += (backwards.empty() ? "" : ", ") + std::string(1, l.symbol);
  }
  return out + "\n  weight: '/n' (1/n), 'p/q', a decimal ('O0.5'), or '*f' ('B*0.25', 'A*-0.5'; negative for " +
         backwards + " only)\n";
}

void print_all(std::ostream& os) {
  os << "Scheme grammar: sub-steps separated by spaces or commas, each a letter with an optional weight\n"
        "(a fraction of the step h; none means 1):\n"
     << letters_line()
     << "  e.g. \"B/2 R B/2 A/2 O A/2 B/2\", \"A1/3 B/2 A1/3 B/2 A1/3\". Faults are reported with their column.\n\n"
        "Presets (total weight of each letter per step; (!) marks a total other than 1):\n";
  for (const SchemePreset& p : scheme_presets()) {
    const Scheme s = p.scheme();
    os << "  " << std::left << std::setw(13) << p.name << std::setw(36) << p.text << totals_with_marks(s) << "\n"
       << "  " << std::setw(13) << "" << p.description << "; defaults: " << variants_text(p.variants) << "\n";
  }
  os << "\nVariants (chosen independently of the scheme; --rotation, --drift, --kick, --metric, --metric-factors):\n";
  print_variants(os, "rotation R", rotation_variants());
  print_variants(os, "drift A", drift_variants());
  print_variants(os, "kick B", kick_variants());
  os << "  thermostat O:\n    " << std::left << std::setw(17) << "exact-ou"
     << "p <- c1 p + c2 c xi, c1 = exp(-gamma tau), c2 = sqrt((1 - c1^2) T), c = lambda (capped by cf_max)\n";
  print_variants(os, "metric", metrics());
  print_variants(os, "metric factors", metric_factor_sets());
  os << "\nNormal streams of the thermostat (simulate --noise; counter-based: a row's draws depend on\n"
        "the seed, the draw and the row only):\n";
  print_docs(os, "noise", noise_stream_docs());
}

std::function<int()> add_schemes(CLI::App& app) {
  auto texts = std::make_shared<std::vector<std::string>>();
  auto* s = app.add_subcommand("schemes", "List the scheme presets, the grammar and the sub-step variants");
  s->add_option("scheme", *texts, "scheme strings or preset names to check (canonical form and letter totals)");
  return [texts] {
    if (texts->empty()) {
      print_all(std::cout);
      return 0;
    }
    for (const std::string& t : *texts) {
      const ResolvedScheme r = resolve_scheme(t);
      std::cout << (r.is_preset ? r.scheme.name + " = " : std::string()) << scheme_text(r.scheme) << "   "
                << totals_with_marks(r.scheme) << "\n";
    }
    return 0;
  };
}

const bool registered = register_command(220, add_schemes);
}  // namespace

}  // namespace cwm::cli

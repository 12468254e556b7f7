// The sub-step letters: one row per letter, read by the grammar (scheme.cpp), the letter totals,
// `cwm schemes`, and (through the forward column in integrators/schemes/letter_forwards.hpp, which is
// checked against this table at compile time) the stepper and the sampling study's linear step.
//
// Adding a letter: a row here; its forward and harmonic linearisation in letter_forwards.hpp (the
// static_assert there names a missing or misplaced row); its reverse mode in
// integrators/substeps/<substep>_backward.hpp, chained in lib/grad/segment_tape.cpp, if the
// gradient tape should run it.
#pragma once
#include <array>
#include <string_view>

namespace cwm {

struct LetterSpec {
  char symbol;
  std::string_view name;      // "kick"
  std::string_view meaning;   // one line for `cwm schemes`
  bool negative_weights;      // may run backwards (composition methods, weight '*-f')
  std::string_view backward;  // where its reverse mode lives (the gradient tape), "" if none
};

// Documentation order: B, R, A, O.
inline constexpr std::array<LetterSpec, 4> kLetters = {{
    {'B', "kick", "p <- p - f h (force - control)", true, "lib/grad/segment_tape.cpp: segment_backward (kick)"},
    {'R', "rotation", "curl rotation over f h", true, "integrators/substeps/rotation_backward.hpp: rotation_backward"},
    {'A', "drift", "position update over f h", true, "integrators/substeps/drift_backward.hpp: drift_seed_backward"},
    {'O', "thermostat", "exact Ornstein-Uhlenbeck over f h", false, "integrators/substeps/thermostat_backward.hpp: thermostat_backward"},
}};

// The row of a letter, or nullptr.
constexpr const LetterSpec* find_letter(char symbol) {
  for (const LetterSpec& l : kLetters)
    if (l.symbol == symbol) return &l;
  return nullptr;
}

// The row index of a letter (kLetters.size() for an unknown one).
constexpr std::size_t letter_index(char symbol) {
  for (std::size_t i = 0; i < kLetters.size(); ++i)
    if (kLetters[i].symbol == symbol) return i;
  return kLetters.size();
}

}  // namespace cwm

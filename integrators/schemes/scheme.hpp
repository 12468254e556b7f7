// A splitting scheme: a sequence of sub-steps, each a letter with a fraction of the step h.
//   B  kick        p <- p - f h (force - control)
//   A  drift       position update over f h
//   O  thermostat  exact Ornstein-Uhlenbeck over f h
//   R  rotation    curl rotation over f h
#pragma once
#include <string>
#include <vector>

namespace cwm {

struct SubStep {
  char op = 'B';
  double fraction = 1.0;
};

struct Scheme {
  std::string name;
  std::vector<SubStep> steps;
};

// The reference BAOAB step (REFERENCE.md 4): "B/2 R B/2 A/2 O A/2 B/2".
inline Scheme seed_scheme() {
  return {"seed", {{'B', 0.5}, {'R', 1.0}, {'B', 0.5}, {'A', 0.5}, {'O', 1.0}, {'A', 0.5}, {'B', 0.5}}};
}

}  // namespace cwm

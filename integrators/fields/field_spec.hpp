// Force fields chosen by a string, as the CLI and the studies name them.
//
// Grammar:   spec := term ('+' term)*      term := name [':' key '=' value (',' key '=' value)*]
//   "harmonic"   "harmonic:omega=2"   "hyperbolic-drive+rank2-curl:s=3"   "double-well:a=2,b=0.25"
// A '+' followed by a digit or '.' belongs to a number ("omega=1e+3"); every other '+' starts a new
// summand. Whitespace around names, keys and values is ignored. Several terms make a SumField.
//
// Fields come from a registry of factories, one per scalar type. The analytic fields of
// analytic.hpp are registered on first use; other fields (the learned `world-model`) are added
// by calling register_field<T>("world-model", factory) once at start-up, after which
// make_field<T> accepts them like any other name, sums included. A factory reads its parameters
// from FieldParams; any parameter it did not read is reported as unknown.
//
// Errors (unknown field, unknown parameter, malformed number, bad syntax) throw cwm::InputError
// with a message naming the fault and the spec.
#pragma once
#include "core/types.hpp"
#include "integrators/fields/analytic.hpp"
#include "integrators/fields/field.hpp"

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace cwm::fields {

// One summand of a spec, before any parameter is interpreted.
struct FieldTerm {
  std::string name;
  std::vector<std::pair<std::string, std::string>> params;  // in the order written
};

// Splits a spec into its terms; throws InputError on syntax errors (empty spec or term, a
// parameter without '=', an empty key or value, a key given twice).
std::vector<FieldTerm> parse_field_spec(const std::string& spec);

// The parameters of one term, read by a factory. Every read marks the key as used.
class FieldParams {
 public:
  FieldParams(std::string field, std::vector<std::pair<std::string, std::string>> params);

  // A finite floating-point number; `fallback` when the key is absent.
  double number(const std::string& key, double fallback);
  // A decimal integer; `fallback` when the key is absent.
  int integer(const std::string& key, int fallback);
  // The raw text (for paths and the like); `fallback` when the key is absent.
  std::string text(const std::string& key, const std::string& fallback);
  bool has(const std::string& key) const;

  // Throws InputError naming the first parameter no read asked for, and listing those read.
  void check_all_used() const;
  const std::string& field() const { return field_; }

 private:
  const std::string* find(const std::string& key);
  std::string field_;
  std::vector<std::pair<std::string, std::string>> params_;
  std::vector<bool> used_;
  std::vector<std::string> asked_;  // the keys the factory read, for the "unknown parameter" message
};

// Builds a field of dimension `dim` from its parameters.
template <class T>
using FieldFactory = std::function<std::unique_ptr<Field<T>>(FieldParams& params, int dim)>;

namespace detail {
template <class T>
void register_analytic_fields(std::map<std::string, FieldFactory<T>>& r) {
  r["harmonic"] = [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    return std::make_unique<HarmonicField<T>>(d, p.number("omega", 1.0));
  };
  r["hyperbolic-drive"] = [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    return std::make_unique<HyperbolicDriveField<T>>(d, p.number("alpha", 0.5));
  };
  r["double-well"] = [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    const double a = p.number("a", 1.0);
    return std::make_unique<DoubleWellField<T>>(d, a, p.number("b", 0.5));
  };
  r["rank2-curl"] = [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    const double s = p.number("s", 1.0);
    const int i = p.integer("i", 0);
    return make_rank2_curl<T>(d, s, i, p.integer("j", 1));
  };
  r["multiplane-curl"] = [](FieldParams& p, int d) -> std::unique_ptr<Field<T>> {
    const double s = p.number("s", 1.0);
    return make_multiplane_curl<T>(d, s, p.integer("planes", default_curl_planes(d)));
  };
}
void check_field_name(const std::string& name);  // letters, digits, '-', '_'; starts with a letter
std::string known_names(const std::vector<std::string>& names);
}  // namespace detail

// The registry of field factories for scalar type T. Registration is not thread-safe: do it
// at start-up, before fields are made concurrently.
template <class T>
std::map<std::string, FieldFactory<T>>& field_registry() {
  static std::map<std::string, FieldFactory<T>> registry = [] {
    std::map<std::string, FieldFactory<T>> r;
    detail::register_analytic_fields<T>(r);
    return r;
  }();
  return registry;
}

// Adds a named field. Registering a name twice is a programming error (std::logic_error).
template <class T>
void register_field(const std::string& name, FieldFactory<T> factory) {
  detail::check_field_name(name);
  auto& r = field_registry<T>();
  if (r.count(name)) throw std::logic_error("field '" + name + "' is already registered");
  r.emplace(name, std::move(factory));
}

template <class T>
std::vector<std::string> field_names() {
  std::vector<std::string> names;
  for (const auto& [name, factory] : field_registry<T>()) names.push_back(name);
  return names;
}

// The field a spec names, in dimension `dim`.
template <class T>
std::unique_ptr<Field<T>> make_field(const std::string& spec, int dim) {
  if (dim < 1) throw InputError("field '" + spec + "': dimension must be >= 1, got " + std::to_string(dim));
  const auto& registry = field_registry<T>();
  std::vector<std::unique_ptr<Field<T>>> terms;
  for (FieldTerm& term : parse_field_spec(spec)) {
    const auto it = registry.find(term.name);
    if (it == registry.end())
      throw InputError("field spec '" + spec + "': unknown field '" + term.name +
                       "' (known: " + detail::known_names(field_names<T>()) + ")");
    FieldParams params(term.name, std::move(term.params));
    terms.push_back(it->second(params, dim));
    params.check_all_used();
  }
  if (terms.size() == 1) return std::move(terms.front());
  return std::make_unique<SumField<T>>(std::move(terms));
}

}  // namespace cwm::fields

// Parsing of field specs and typed reading of their parameters (field_spec.hpp).
#include "integrators/fields/field_spec.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <system_error>

namespace cwm::fields {
namespace {

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

// Splits at every '+' that is not followed by a digit or '.', so exponents such as 1e+3 survive.
std::vector<std::string> split_terms(const std::string& spec) {
  std::vector<std::string> parts;
  std::string cur;
  for (size_t k = 0; k < spec.size(); ++k) {
    const bool number_sign =
        k + 1 < spec.size() && (std::isdigit(static_cast<unsigned char>(spec[k + 1])) || spec[k + 1] == '.');
    if (spec[k] == '+' && !number_sign) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += spec[k];
    }
  }
  parts.push_back(cur);
  return parts;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t k = 0; k <= s.size(); ++k)
    if (k == s.size() || s[k] == sep) {
      parts.push_back(s.substr(start, k - start));
      start = k + 1;
    }
  return parts;
}

}  // namespace

std::vector<FieldTerm> parse_field_spec(const std::string& spec) {
  const auto fail = [&](const std::string& what) { throw InputError("field spec '" + spec + "': " + what); };
  if (trim(spec).empty()) fail("empty");
  std::vector<FieldTerm> terms;
  for (const std::string& raw : split_terms(spec)) {
    const std::string text = trim(raw);
    if (text.empty()) fail("empty summand (a '+' with nothing on one side)");
    FieldTerm term;
    const size_t colon = text.find(':');
    term.name = trim(text.substr(0, colon));
    if (term.name.empty()) fail("summand '" + text + "' has no field name");
    if (colon != std::string::npos) {
      const std::string list = text.substr(colon + 1);
      if (trim(list).empty()) fail("'" + term.name + ":' is followed by no parameters");
      for (const std::string& item : split(list, ',')) {
        const size_t eq = item.find('=');
        if (eq == std::string::npos) fail("parameter '" + trim(item) + "' of '" + term.name + "' has no '='");
        std::string key = trim(item.substr(0, eq)), value = trim(item.substr(eq + 1));
        if (key.empty()) fail("a parameter of '" + term.name + "' has an empty name");
        if (value.empty()) fail("parameter '" + key + "' of '" + term.name + "' has an empty value");
        for (const auto& [k, v] : term.params)
          if (k == key) fail("parameter '" + key + "' of '" + term.name + "' is given twice");
        term.params.emplace_back(std::move(key), std::move(value));
      }
    }
    terms.push_back(std::move(term));
  }
  return terms;
}

FieldParams::FieldParams(std::string field, std::vector<std::pair<std::string, std::string>> params)
    : field_(std::move(field)), params_(std::move(params)), used_(params_.size(), false) {}

const std::string* FieldParams::find(const std::string& key) {
  asked_.push_back(key);
  for (size_t k = 0; k < params_.size(); ++k)
    if (params_[k].first == key) {
      used_[k] = true;
      return &params_[k].second;
    }
  return nullptr;
}

bool FieldParams::has(const std::string& key) const {
  for (const auto& [k, v] : params_)
    if (k == key) return true;
  return false;
}

double FieldParams::number(const std::string& key, double fallback) {
  const std::string* v = find(key);
  if (!v) return fallback;
  // from_chars does not accept a leading '+'; allow it, as people write "s=+2".
  const char* first = v->data() + (v->front() == '+' && v->size() > 1 ? 1 : 0);
  const char* last = v->data() + v->size();
  double x = 0;
  const auto res = std::from_chars(first, last, x);
  if (res.ec != std::errc() || res.ptr != last || !std::isfinite(x))
    throw InputError(field_ + ": parameter " + key + "='" + *v + "' is not a finite number");
  return x;
}

int FieldParams::integer(const std::string& key, int fallback) {
  const std::string* v = find(key);
  if (!v) return fallback;
  const char* first = v->data() + (v->front() == '+' && v->size() > 1 ? 1 : 0);
  const char* last = v->data() + v->size();
  int x = 0;
  const auto res = std::from_chars(first, last, x);
  if (res.ec != std::errc() || res.ptr != last)
    throw InputError(field_ + ": parameter " + key + "='" + *v + "' is not an integer");
  return x;
}

std::string FieldParams::text(const std::string& key, const std::string& fallback) {
  const std::string* v = find(key);
  return v ? *v : fallback;
}

void FieldParams::check_all_used() const {
  for (size_t k = 0; k < params_.size(); ++k)
    if (!used_[k])
      throw InputError(field_ + ": unknown parameter '" + params_[k].first + "'" +
                       (asked_.empty() ? std::string(" (it takes none)")
                                       : " (it takes: " + detail::known_names(asked_) + ")"));
}

namespace detail {

void check_field_name(const std::string& name) {
  bool ok = !name.empty() && std::isalpha(static_cast<unsigned char>(name.front()));
  for (const char c : name) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_');
  if (!ok) throw std::logic_error("invalid field name '" + name + "' (letters, digits, '-', '_'; a letter first)");
}

std::string known_names(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

}  // namespace detail
}  // namespace cwm::fields

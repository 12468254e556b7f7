// The scheme grammar (scheme.hpp): a hand-written scanner, because the error messages must name
// the column of the fault, and canonical printing.
#include "integrators/schemes/scheme.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <system_error>

#include "core/types.hpp"

namespace cwm {
namespace {

bool is_sep(char c) { return c == ' ' || c == '\t' || c == ','; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_letter(char c) { return find_letter(c) != nullptr; }

// "B kick, R rotation, A drift, O thermostat": the letters for error messages.
std::string letter_list() {
  std::string out;
  for (const LetterSpec& l : kLetters) {
    if (!out.empty()) out += ", ";
    out += l.symbol;
    out += ' ';
    out += l.name;
  }
  return out;
}

class SchemeScanner {
 public:
  explicit SchemeScanner(const std::string& text) : s_(text) {}

  Scheme parse() {
    Scheme sc;
    sc.name = s_;
    skip_seps();
    if (at_end()) fail(k_, "the scheme has no sub-steps (letters: " + letter_list() + ")");
    while (!at_end()) {
      sc.steps.push_back(step());
      const size_t before = k_;
      skip_seps();
      if (!at_end() && k_ == before)
        fail(k_, std::string("expected a space or ',' before '") + s_[k_] + "' (sub-steps must be separated)");
    }
    return sc;
  }

 private:
  [[noreturn]] void fail(size_t at, const std::string& what) const {
    throw InputError("scheme '" + s_ + "': column " + std::to_string(at + 1) + ": " + what);
  }
  bool at_end() const { return k_ >= s_.size(); }
  void skip_seps() {
    while (!at_end() && is_sep(s_[k_])) ++k_;
  }

  SubStep step() {
    const size_t start = k_;
    const char c = s_[k_];
    if (!is_letter(c)) {
      if (c >= 'a' && c <= 'z' && is_letter(char(c - 'a' + 'A')))
        fail(k_, std::string("unknown sub-step letter '") + c + "' (letters are upper case: '" + char(c - 'a' + 'A') +
                     "')");
      fail(k_, std::string("unknown sub-step letter '") + c + "' (letters: " + letter_list() + ")");
    }
    ++k_;
    SubStep st{c, 1.0};
    if (!at_end() && s_[k_] == '*') {
      ++k_;
      bool negative = false;
      if (!at_end() && s_[k_] == '-') negative = true, ++k_;
      st.fraction = number("after '*'");
      if (negative) st.fraction = -st.fraction;
    } else {
      if (!at_end() && (is_digit(s_[k_]) || s_[k_] == '.')) st.fraction = number("");
      if (!at_end() && s_[k_] == '/') {
        ++k_;
        const size_t at = k_;
        if (at_end() || !is_digit(s_[k_])) fail(at, "expected a positive integer after '/'");
        const double q = number("after '/'");
        if (q != std::floor(q) || !(q >= 1)) fail(at, "the denominator after '/' must be a positive integer");
        st.fraction /= q;
      }
    }
    if (!at_end() && !is_sep(s_[k_])) {
      if (is_letter(s_[k_])) return finish(st, start);  // the separator check reports it
      fail(k_, std::string("unexpected '") + s_[k_] + "' in the weight of '" + c + "'");
    }
    return finish(st, start);
  }

  SubStep finish(SubStep st, size_t start) const {
    if (!std::isfinite(st.fraction)) fail(start, std::string("the weight of '") + st.op + "' is not finite");
    if (st.fraction == 0.0) fail(start, std::string("the weight of '") + st.op + "' is zero");
    const LetterSpec& l = *find_letter(st.op);
    if (st.fraction < 0 && !l.negative_weights)
      fail(start, std::string("the ") + std::string(l.name) + " '" + st.op +
                      "' cannot have a negative weight (it cannot run backwards)");
    return st;
  }

  // An unsigned decimal number: digits ['.' digits] [exponent].
  double number(const std::string& where) {
    const size_t at = k_;
    size_t e = k_;
    while (e < s_.size() && is_digit(s_[e])) ++e;
    if (e < s_.size() && s_[e] == '.') {
      ++e;
      while (e < s_.size() && is_digit(s_[e])) ++e;
    }
    if (e < s_.size() && (s_[e] == 'e' || s_[e] == 'E')) {
      size_t x = e + 1;
      if (x < s_.size() && (s_[x] == '+' || s_[x] == '-')) ++x;
      if (x < s_.size() && is_digit(s_[x])) {
        while (x < s_.size() && is_digit(s_[x])) ++x;
        e = x;
      }
    }
    double v = 0;
    const auto res = std::from_chars(s_.data() + at, s_.data() + e, v);
    if (e == at || res.ec != std::errc() || res.ptr != s_.data() + e)
      fail(at, "expected a number" + (where.empty() ? std::string() : " " + where));
    k_ = e;
    return v;
  }

  const std::string& s_;
  size_t k_ = 0;
};

std::string shortest(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// "", "/n", "p/q" or "*f" for a weight.
std::string weight_text(double f) {
  if (f == 1.0) return "";
  if (f > 0) {
    if (f == std::round(f) && f < 1e6) return std::to_string(static_cast<long long>(f));
    for (int q = 2; q <= 64; ++q) {
      const double p = std::round(f * q);
      // p < 2^53: an integer the cast to long long below represents exactly (a weight such as
      // 1e300 is written as *1e300 instead; the cast of a larger p would be undefined).
      if (p >= 1 && p < 9007199254740992.0 && p / q == f) {
        // q is the smallest denominator that works, so p/q is in lowest terms. (Strings are
        // appended rather than built by "literal" + string: GCC 12 -Wrestrict false positive.)
        std::string out = p == 1 ? std::string() : std::to_string(static_cast<long long>(p));
        out += '/';
        out += std::to_string(q);
        return out;
      }
    }
  }
  std::string out(1, '*');
  out += shortest(f);
  return out;
}

}  // namespace

Scheme parse_scheme(const std::string& text) { return SchemeScanner(text).parse(); }

std::string scheme_text(const Scheme& s) {
  std::string out;
  for (const SubStep& st : s.steps) {
    if (!out.empty()) out += ' ';
    out += st.op;
    out += weight_text(st.fraction);
  }
  return out;
}

double LetterTotals::of(char letter) const {
  const std::size_t i = letter_index(letter);
  return i < total.size() ? total[i] : 0.0;
}

LetterTotals letter_totals(const Scheme& s) {
  LetterTotals t;
  for (const SubStep& st : s.steps) {
    const std::size_t i = letter_index(st.op);
    if (i == kLetters.size())
      throw InputError(std::string("scheme '") + s.name + "': unknown sub-step letter '" + st.op + "'");
    t.total[i] += st.fraction;
  }
  return t;
}

std::string format_totals(const LetterTotals& t) {
  std::string out;
  for (const LetterSpec& l : kLetters) {
    const char c = l.symbol;
    const double v = t.of(c);
    if (v == 0.0) continue;
    if (!out.empty()) out += ", ";
    out += c;
    out += ' ';
    out += shortest(v);
  }
  return out;
}

std::string inconsistent_letters(const LetterTotals& t, double tol) {
  std::string out;
  for (const LetterSpec& l : kLetters) {
    const char c = l.symbol;
    const double v = t.of(c);
    if (v != 0.0 && std::abs(v - 1.0) > tol) out += c;
  }
  return out;
}

}  // namespace cwm

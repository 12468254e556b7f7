// Observers inside a step. The Stepper calls observer.before(e) and observer.after(e) around every
// sub-step, where e (a SubStepEvent) names the sub-step (index in the scheme, letter, weight, tau)
// and shows the state and the field values it uses:
//   e.z(), e.p()      the state (before: what the sub-step starts from; after: what it made)
//   e.values()        the field's values at z: for B the evaluation whose kick it applies (cached,
//                     so asking costs nothing); elsewhere evaluated on demand if stale (counted as
//                     a field evaluation, like any other)
//   e.net_kick()      B: the net (squashed) kick it applies (after values())
//   e.curl(), e.planes()  R (after): the curl it rotated with, dense [B, D*D] or in plane form;
//                     e.rotated() says whether it rotated at all (rotation off, or no curl)
//   e.xi()            O (after): the normals it drew
// An observer may define either function or both; NoSubStepObserver, the default, defines none,
// and the calls compile away (`if constexpr`), so an unobserved step costs what it always did.
// Observers must not change z or p: they measure, the letters act.
#pragma once
#include <tuple>
#include <type_traits>
#include <vector>

#include "integrators/fields/field.hpp"
#include "integrators/schemes/scheme.hpp"

namespace cwm {

template <class T>
class SubStepContext;

template <class T>
struct SubStepEvent {
  int index;           // position of the sub-step in the scheme
  const SubStep& sub;  // letter and weight
  double tau;          // weight * h
  SubStepContext<T>& c;

  char letter() const { return sub.op; }
  double weight() const { return sub.fraction; }
  const Mat<T>& z() const { return c.z(); }
  const Mat<T>& p() const { return c.p(); }
  const FieldValues<T>& values() const { return c.values(); }
  const Mat<T>& net_kick() const { return c.net_kick(); }
  bool rotated() const { return c.curl_valid() && c.params().rotation_on && c.field().has_curl(); }
  const Mat<T>& curl() const { return c.curl(); }
  const std::vector<CurlPlane>* planes() const { return c.planes(); }
  const Mat<T>& xi() const { return c.xi(); }
};

// The default: observes nothing.
struct NoSubStepObserver {};

template <class O, class T>
concept observes_before = requires(std::remove_reference_t<O>& o, const SubStepEvent<T>& e) { o.before(e); };
template <class O, class T>
concept observes_after = requires(std::remove_reference_t<O>& o, const SubStepEvent<T>& e) { o.after(e); };

// Several observers at once: each sees every sub-step, in order.
template <class... Os>
struct ObserverList {
  std::tuple<Os&...> observers;
  explicit ObserverList(Os&... os) : observers(os...) {}
  template <class E>
  void before(const E& e) {
    std::apply([&](auto&... o) { (call_before(o, e), ...); }, observers);
  }
  template <class E>
  void after(const E& e) {
    std::apply([&](auto&... o) { (call_after(o, e), ...); }, observers);
  }

 private:
  template <class O, class E>
  static void call_before(O& o, const E& e) {
    if constexpr (requires { o.before(e); }) o.before(e);
  }
  template <class O, class E>
  static void call_after(O& o, const E& e) {
    if constexpr (requires { o.after(e); }) o.after(e);
  }
};

}  // namespace cwm

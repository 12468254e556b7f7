// The force-field interface every integrator sub-step and reference solver reads.
//
// Sign convention (the reference's): `force` is the gradient-like field of the potential, so the
// momentum equation is  dp/dt = -force + control - gamma p + beta lambda^-2 F p.  For a
// conservative analytic field force = grad Phi exactly; for the learned world model `force` is the
// potential net's force head, which is *not* the gradient of its `phi` (REFERENCE.md 7.6).
#pragma once
#include <string>
#include <vector>

#include "core/types.hpp"

namespace cwm {

// Values of a field at a batch of points z [B, D].
template <class T>
struct FieldValues {
  Mat<T> force;    // [B, D]
  Mat<T> control;  // [B, D]; zero for fields without a control part
  Mat<T> phi;      // [B, 1]  the potential whose energy the integrators monitor
};

// One coordinate-plane rotation of a constant curl: F_ij = strength, F_ji = -strength.
struct CurlPlane {
  int i, j;
  double strength;
};

// A force field on the ball (or on R^D, for the flat metric). One level of virtual dispatch:
// the CLI and the studies choose fields at run time, and one evaluation is a batched
// computation, so the call costs nothing that matters.
template <class T>
class Field {
 public:
  virtual ~Field() = default;
  virtual int dim() const = 0;
  // Fills force, control and phi at z [B, D].
  virtual void evaluate(const Mat<T>& z, FieldValues<T>& out) const = 0;
  // Fills force and control at z, equal to evaluate()'s, and may leave phi stale: what a kick
  // needs. Fields whose phi costs extra (a closed-form atanh, say) override it; by default it is
  // evaluate().
  virtual void evaluate_forces(const Mat<T>& z, FieldValues<T>& out) const { evaluate(z, out); }
  // Whether curl() is non-zero; schemes skip the rotation when it is not.
  virtual bool has_curl() const = 0;
  // The antisymmetric curl F(z) [B, D*D] (row b holds a row-major D x D matrix), *before* the
  // coupling beta_curl of the rotation sub-step.
  virtual void curl(const Mat<T>& z, Mat<T>& F) const = 0;
  // A curl that is constant and a sum of rotations in coordinate planes with pairwise disjoint
  // axes may say so: the rotation sub-step then acts plane by plane, O(planes) work per particle
  // instead of a D x D matrix (a Cayley solve is O(D^3)). The planes must sum to curl(). nullptr
  // (the default): only curl() is known.
  virtual const std::vector<CurlPlane>* curl_planes() const { return nullptr; }
  virtual std::string name() const = 0;
};

// A field that is another field with some part changed: everything is forwarded to `inner`, so a
// wrapper overrides only what it changes. evaluate_forces() is deliberately not forwarded: its
// default calls this->evaluate(), so a wrapper that changes evaluate() changes the kicks as well.
template <class T>
class ForwardingField : public Field<T> {
 public:
  explicit ForwardingField(const Field<T>& inner) : inner_(inner) {}
  int dim() const override { return inner_.dim(); }
  void evaluate(const Mat<T>& z, FieldValues<T>& out) const override { inner_.evaluate(z, out); }
  bool has_curl() const override { return inner_.has_curl(); }
  void curl(const Mat<T>& z, Mat<T>& F) const override { inner_.curl(z, F); }
  const std::vector<CurlPlane>* curl_planes() const override { return inner_.curl_planes(); }
  std::string name() const override { return inner_.name(); }

 protected:
  const Field<T>& inner() const { return inner_; }

 private:
  const Field<T>& inner_;
};

}  // namespace cwm

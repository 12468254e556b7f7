// n BAOAB steps of the reference scheme at a fixed context (action a, chart weights rw), taped,
// and their reverse pass. This is the rollout's inner loop over the sub-steps of one horizon
// step and the whole of the supervised integration.
//
// The forward calls the integrator library's own sub-step functions (kick, rotate, drift_seed,
// thermostat) and evaluates the field through the same plans as WorldModel, so its values are
// those of Stepper with seed_scheme() bit for bit; the reverse pass recomputes each sub-step's
// intermediates from the inputs kept here. Each sub-step's reverse pass sits beside its forward
// (integrators/substeps/{drift,rotation,thermostat,risk_metric}_backward.hpp; the kick's is one
// line in segment_backward); this file chains them over a step. Only the reference variants are
// supported (seed scheme, seed drift, Poincare metric), with the rotation boris-reference (the
// reference's) or one of the trainable variants cayley and exp (trainable_rotation_variants()).
#pragma once
#include <vector>

#include "grad/model_tape.hpp"
#include "random/noise.hpp"
#include "integrators/schemes/stepper.hpp"
#include "model/hodge_observer.hpp"

namespace cwm::grad {

// The rotation variants the reverse pass supports: boris-reference, cayley, exp.
const std::vector<RotationVariant>& trainable_rotation_variants();
// parse_rotation_variant restricted to those (InputError listing them otherwise).
RotationVariant parse_trainable_rotation(const std::string& name);

// The step constants of a StepParams (InputError for variants other than the reference's, but
// for the rotation, which may be any of trainable_rotation_variants()).
struct StepConstants {
  double h = 0, F_max = 0, V_alg = 0, cf_max = 0, beta = 0;
  double risk_alpha = 0;  // > 0: the risk-adaptive metric (integrators/substeps/risk_metric.hpp)
  bool rotation = false;
  RotationVariant rotation_variant = RotationVariant::BorisReference;
  OUCoefficients ou;
};
StepConstants step_constants(const StepParams& p);

// A noise source that remembers its last draw (the thermostat's reverse pass needs xi).
class RecordingNoise final : public NoiseSource<double> {
 public:
  explicit RecordingNoise(NoiseSource<double>& inner) : inner_(inner) {}
  void normal(M& xi) override {
    inner_.normal(xi);
    last = xi;
  }
  M last;

 private:
  NoiseSource<double>& inner_;
};

struct StepRecord {
  M pm, pr, p1, za, p2, xi;  // p after the first kick, the rotation, the second kick; z after the first
                             // drift; p after the thermostat; the thermostat's draw
  CurlEval curl;
  HodgeDiagnostics<double> hodge;
  M risk;   // the risk tensor T [B, D*D] at the step's start (risk metric only)
  V scale;  // s = 1 + alpha ||T||_F [B] (risk metric only)
};

struct Segment {
  M a, rw;
  std::vector<FieldEval> evals;   // n + 1: the field at z_0 .. z_n (evals[s].z = z_s)
  std::vector<StepRecord> steps;  // n
  std::vector<M> p;               // n + 1 momenta p_0 .. p_n
  const M& z(size_t s) const { return evals[s].z; }
  const M& phi(size_t s) const { return evals[s].phi; }  // phi after step s-1 (s >= 1): the step's return value
  size_t n() const { return steps.size(); }
};

Segment segment_forward(const ModelPlans& P, const StepConstants& k, const M& z0, const M& p0, const M& a, const M& rw,
                        int n, NoiseSource<double>& noise);

// Cotangents of the segment's states and diagnostics. dz, dp, dphi have n + 1 entries (state s);
// dharmonic has n entries (empty matrices: no cotangent). Unused entries may be empty.
// dcurl_size is the cotangent of every R sub-step's sum over rows of ||T||_F^2 (the curl-size
// penalty, loss_terms/curl_size.hpp); 0: none.
struct SegmentSeeds {
  std::vector<M> dz, dp, dphi, dharmonic;
  double dcurl_size = 0;
  void resize(size_t n) {
    dz.assign(n + 1, M()), dp.assign(n + 1, M()), dphi.assign(n + 1, M()), dharmonic.assign(n, M());
  }
};

// Cotangents of the initial state (dz0, dp0, overwritten) and of rw (accumulated when drw is
// non-null); plan cotangents accumulated into pg.
void segment_backward(const ModelPlans& P, const StepConstants& k, const Segment& seg, const SegmentSeeds& seeds,
                      PlanGrads& pg, M& dz0, M& dp0, M* drw);

// The R sub-step's forward for cayley and exp (the reference's is inlined in segment_forward).
void rotate_trainable(M& p, const M& z, const M& F, double tau, double beta, RotationVariant variant);

}  // namespace cwm::grad

// The forward R sub-step of the non-reference trainable variants (cayley, exp), in its own
// translation unit: segment_forward keeps its single call of rotate() with the reference's
// variant as a constant, so the compiler builds the reference's training step exactly as before
// the variants were trainable (bit for bit, scripts/train-default-model.sh).
#include "grad/segment_tape.hpp"
#include "integrators/substeps/rotation.hpp"

namespace cwm::grad {

void rotate_trainable(M& p, const M& z, const M& F, double tau, double beta, RotationVariant variant) {
  rotate(p, z, F, tau, beta, variant, Metric::Poincare);
}

}  // namespace cwm::grad

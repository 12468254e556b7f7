// What the fits layer's results (integrators/fits/) are made of, for the codec (codec.hpp): the
// studies that fit (hodge, hodge_fit) gather their Ceres fits from every MPI rank whole, every
// field listed once here, so the layer below need not know the codec.
#pragma once
#include "common/codec.hpp"
#include "integrators/fits/conservativity_defect.hpp"
#include "integrators/fits/hodge_fit.hpp"
#include "integrators/fits/identification.hpp"

namespace cwm::fits {

// The basis's monomial tables follow from its five constructor arguments.
CWM_CODEC_REBUILT_FROM(HodgeBasis, b, b.dim(), b.phi_degree(), b.curl_degree(), b.radius(), b.boundary())
// A result holds its basis, which has no default; this smallest valid one is overwritten by decode.
CWM_CODEC_BLANK(HodgeFitResult, HodgeFitResult(HodgeBasis(1, 0, -1, 0.5)))
CWM_CODEC_FIELDS_OF(HodgeFitResult, r, r.basis, r.phi_coef, r.curl_coef, r.z, r.f, r.fit, r.holdout, r.residuals,
                    r.parameters, r.nonzeros_per_row, r.linear_solver, r.iterations, r.seconds_total,
                    r.seconds_jacobian, r.seconds_linear_solver, r.seconds_features, r.initial_cost, r.final_cost,
                    r.converged, r.termination)
CWM_CODEC_FIELDS_OF(IdentifyResult, r, r.fitted, r.start, r.estimate, r.truth, r.std_error, r.identifiable,
                    r.initial_cost, r.final_cost, r.rms_position_error, r.iterations, r.seconds, r.converged,
                    r.termination, r.scheme)
// HodgeFractions, ConservativityDefect and PhysicalParams are plain numbers: encoded as their bytes.
static_assert(std::is_trivially_copyable_v<HodgeFractions> && std::is_trivially_copyable_v<ConservativityDefect> &&
              std::is_trivially_copyable_v<PhysicalParams>);

}  // namespace cwm::fits

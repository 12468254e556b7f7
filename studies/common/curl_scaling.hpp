// The world model with its curl head's output scaled by s: F_s(z, a) = s F(z, a) exactly, every
// other head unchanged, so a study can ask what the objective says about the curl's size
// ("the loss along a scaling of the curl head's output", issue 14).
//
// Why curl_net.attn.output and not the last layer curl_net.out: out is a SpectralLinear without
// bias whose applied weight is W / max(sigma(W), 1) (nn/spectral_linear.hpp), so scaling W by s
// scales the output by s only while s sigma(W) <= 1; once the spectral cap binds, 2 W applies the
// same weight as W. The curl is C(z, a) values (H attn.output)^T (nn::make_plan, nn::attend):
// linear in the attention's output projection, a plain matrix that only the curl net's own plan
// uses, so scaling it scales F by s for every s >= 0 (tests/studies/curl_scaling_test.cpp).
#pragma once
#include "model/world_model.hpp"

namespace cwm::study {

template <class T>
WorldModel<T> with_scaled_curl(const WorldModel<T>& m, double s) {
  WorldModel<T> out = m;
  out.mutable_params().curl_net.attn.output *= T(s);
  out.prepare();
  return out;
}

}  // namespace cwm::study

#pragma once
// The reference trajectory r(t) = [z_r, w_r, theta_r, q_r]. As in the paper only the depth is
// commanded; w_r = theta_r = q_r = 0 (the controller's feedback on those channels damps the motion).
#include <string>

#include "scv/hil/types.hpp"

namespace scv::hil {

struct ReferenceSpec {
  std::string type = "step";  // "step" | "sine" | "constant"
  double amplitude_m = 1.0;   // step height, or sine amplitude A (m)
  double frequency_hz = 1.0;  // sine only: f in z_r = A sin(2 pi f (t - start_s))
  double start_s = 0.0;       // step time t0 / sine start; before it z_r = offset_m
  double offset_m = 0.0;      // depth before the step / sine centre / the constant depth
};

class ReferenceGenerator {
 public:
  explicit ReferenceGenerator(ReferenceSpec spec);
  // step:     z_r = offset + (t >= start ? amplitude : 0)
  // sine:     z_r = offset + (t >= start ? amplitude sin(2 pi f (t - start)) : 0)
  // constant: z_r = offset
  Vec4 at(double t) const;
  const ReferenceSpec& spec() const { return spec_; }

 private:
  ReferenceSpec spec_;
};

}  // namespace scv::hil

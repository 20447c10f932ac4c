#pragma once
// The two halves of SdpProblem::validate() (same checks, same messages; validate() is both in
// order). IpmSolver repeats only these for a problem whose F_i (i >= 1) and block sizes are
// exactly those of its previous, fully validated solve (the controller's steps: only F_0 changes).
#include "scv/sdp/sdp_problem.hpp"

namespace scv::sdp::detail {

// Matrix count m + 1, block sizes != 0, c finite.
void validateShape(const SdpProblem& p);
// F_k's entries: in their block, upper triangle, diagonal in diagonal blocks, finite, not duplicated.
void validateMatrix(const SdpProblem& p, int k);

}  // namespace scv::sdp::detail

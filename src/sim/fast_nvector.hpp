// Private to src/sim: optimised serial N_Vector kernels, bit-identical to SUNDIALS' own
// (fast_nvector.cpp explains why and how).
#pragma once

#include <sundials/sundials_nvector.h>

namespace dobibs::sundials {

/// Points v's operation table (linear sums and combinations, scaling, element-wise ops, WRMS
/// and max norms) at the compiled kernels. Clones of v made afterwards inherit them.
void install_fast_kernels(N_Vector v);

}  // namespace dobibs::sundials

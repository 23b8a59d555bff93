// The wind process: the chosen model's source (src/core/wind/, one file per model) on the grid.
#include "dobibs/core/wind.hpp"

#include <stdexcept>

namespace dobibs {

WindProcess::WindProcess(const WindParams& params, std::uint64_t seed)
    : step_(params.step), stochastic_(params.changes_in_time()), rng_(seed) {
  if (!consistent(params.model, params.params, kWindModels))
    throw std::logic_error(
        "WindProcess: wind.model with another model's parameters (use WindParams::select)");
  source_ = std::visit([&](const auto& p) { return make_wind_source(p, params); }, params.params);
  w_ = source_->start(rng_);
}

}  // namespace dobibs

// The control loops behind make_control_loop (private to src/sim): each in its own file.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "dobibs/sim/control_loop.hpp"

namespace dobibs {

/// The controller ticked at controller.rate with a zero-order hold (control_loop.cpp).
std::unique_ptr<ControlLoop> make_sampled_loop(const Scenario& sc, const Plant& plant,
                                               const LoopOptions& options);
/// The controller's states in the integrator, evaluated in the right-hand side
/// (control_loop.cpp).
std::unique_ptr<ControlLoop> make_continuous_loop(const Scenario& sc, const Plant& plant,
                                                  const LoopOptions& options);
/// The SITL replica's pipeline around the law (sitl_loop.cpp).
std::unique_ptr<ControlLoop> make_sitl_loop(const Scenario& sc, const Plant& plant,
                                            const LoopOptions& options);
/// The SITL loop's own channels (what the law was fed, LPE's state and covariance, the
/// attitude filter's output, the GPS age at fusion; sitl_loop.cpp).
std::vector<Channel> sitl_loop_channels();

/// The law a loop flies: options.make_controller's, else the registry's, for `params` (default:
/// the scenario's controller section).
std::unique_ptr<Controller> build_law(const LoopOptions& options, const Scenario& sc,
                                      const ControllerParams* params = nullptr);
/// Why a law's guard ended the run: its guards' names and descriptions.
std::string guard_reason(const std::vector<RunGuard>& guards);
/// The outcome of a controller status other than kOk (`law` says why it failed: kLawError).
LoopOutcome controller_outcome(ControllerStatus st, const std::vector<RunGuard>& guards,
                               const Controller* law = nullptr);

/// Two event times closer than this are the same instant (all grids are multiples of >= 1e-6 s).
constexpr double kLoopTimeEps = 1e-9;

}  // namespace dobibs

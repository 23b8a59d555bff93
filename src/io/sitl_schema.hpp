// The schema of the SITL replica's `sitl:` section: the enum names of its ablation
// switches, one visit per parameter struct, and the preset-first reader. Private to
// scenario_io.cpp (included once, after schema.hpp).
#pragma once

#include "dobibs/sitl/replica.hpp"
#include "schema.hpp"

namespace dobibs::schema {

// The SITL replica (`sitl:`): a preset, the ablation switches, then every parameter.
using sitl::AuthorsCodeParams;
using sitl::SitlPipelineParams;
using sitl::SitlReplicaParams;
const Names<SitlReplicaParams::Delays> kSitlDelays = {
    {"authors", SitlReplicaParams::Delays::kAuthors},
    {"matched", SitlReplicaParams::Delays::kMatched},
    {"nearest", SitlReplicaParams::Delays::kNearest},
    {"per_fix", SitlReplicaParams::Delays::kPerFix}};
const Names<SitlReplicaParams::Rates> kSitlRates = {{"authors", SitlReplicaParams::Rates::kAuthors},
                                                    {"250hz", SitlReplicaParams::Rates::k250Hz}};
const Names<bool> kSitlEstimators = {{"lpe", false}, {"truth", true}};
const Names<SitlPipelineParams::Allocation> kSitlMixers = {
    {"px4_quad_wide", SitlPipelineParams::Allocation::kPx4QuadWide},
    {"ideal", SitlPipelineParams::Allocation::kIdeal}};
const Names<SitlPipelineParams::OutputStage> kSitlOutputs = {
    {"authors", SitlPipelineParams::OutputStage::kAuthors},
    {"ideal", SitlPipelineParams::OutputStage::kIdeal}};
const Names<AuthorsCodeParams::Reset> kSitlResets = {
    {"none", AuthorsCodeParams::Reset::kNone},
    {"every_loop_after_use", AuthorsCodeParams::Reset::kEveryLoopAfterUse},
    {"before_switch_on", AuthorsCodeParams::Reset::kBeforeSwitchOn}};
const Names<AuthorsCodeParams::ULaw> kSitlULaws = {{"stored", AuthorsCodeParams::ULaw::kStored},
                                                   {"updated", AuthorsCodeParams::ULaw::kUpdated}};
const Names<AuthorsCodeParams::ObserverGate> kSitlObserverGates = {
    {"always", AuthorsCodeParams::ObserverGate::kAlways},
    {"active_only", AuthorsCodeParams::ObserverGate::kActiveOnly}};
const Names<AuthorsCodeParams::ThrustOutput> kSitlThrustOutputs = {
    {"law", AuthorsCodeParams::ThrustOutput::kLaw},
    {"pid2019", AuthorsCodeParams::ThrustOutput::kPid2019}};

template <class V>
void visit(V& v, sitl::JitterParams& p) {
  v("mean", p.mean, range(1e-4, 10.0));
  v("spread", p.spread, nonneg());
  v("quantum", p.quantum, nonneg());
  v("min_period", p.min_period, nonneg());
}
template <class V>
void visit(V& v, sitl::JmavsimSensorParams& p) {
  v("noise_acc", p.noise_acc, nonneg());
  v("noise_gyo", p.noise_gyo, nonneg());
  v("noise_mag", p.noise_mag, nonneg());
  v("noise_prs", p.noise_prs, nonneg());
  v("gps_interval", p.gps_interval, range(1e-3, 10.0));
  v("gps_delay", p.gps_delay, range(0.0, 10.0));
  v("gps_noise_std_dev", p.gps_noise_std_dev, nonneg());
  v("gps_correlation_time", p.gps_correlation_time, range(1.0, 1e9));
}
template <class V>
void visit(V& v, sitl::LpeParams& p) {
  v("gps_delay", p.gps_delay, range(0.0, 0.5));
  v("x_lp", p.x_lp, positive());
  v("acc_xy", p.acc_xy, positive());
  v("acc_z", p.acc_z, positive());
  v("bar_z", p.bar_z, positive());
  v("gps_xy", p.gps_xy, positive());
  v("gps_z", p.gps_z, positive());
  v("gps_vxy", p.gps_vxy, positive());
  v("gps_vz", p.gps_vz, positive());
  v("pn_p", p.pn_p, nonneg());
  v("pn_v", p.pn_v, nonneg());
  v("pn_b", p.pn_b, nonneg());
  v("gravity", p.gravity, range(0.0, 100.0));
}
template <class V>
void visit(V& v, sitl::AttitudeQParams& p) {
  v("w_acc", p.w_acc, nonneg());
  v("w_mag", p.w_mag, nonneg());
  v("w_gyro_bias", p.w_gyro_bias, nonneg());
  v("bias_max", p.bias_max, nonneg());
  v("lp_cutoff", p.lp_cutoff, positive());
}
template <class V>
void visit(V& v, sitl::OutputPathParams& p) {
  v("hover_thrust", p.hover_thrust, finite());
  v("thrust_gain", p.thrust_gain, positive());
  v("hover_normalised", p.hover_normalised, range(0.0, 1.0));
  v("thrust_min", p.thrust_min, range(0.0, 1.0));
  v("thrust_max", p.thrust_max, range(0.0, 1.0));
  v("inertia", p.inertia, positive());
  v("torque_max", p.torque_max, range(0.0, 1.0));
}
template <class V>
void visit(V& v, AuthorsCodeParams& p) {
  v("enabled", p.enabled);
  v.choice("integrator_reset", p.integrator_reset, kSitlResets);
  v("integrate_then_use", p.integrate_then_use);
  v.choice("u_in_law", p.u_in_law, kSitlULaws);
  v("clamp_delta1", p.clamp_delta1, nonneg());
  v("clamp_u", p.clamp_u, nonneg());
  v("clamp_z", p.clamp_z, nonneg());
  v("dhat_clamp", p.dhat_clamp, nonneg());
  v("z_stop", p.z_stop, nonneg());
  v.choice("thrust_output", p.thrust_output, kSitlThrustOutputs);
  v.choice("observer_gate", p.observer_gate, kSitlObserverGates);
  v("z_carry_over", p.z_carry_over, finite());
  v("torque_extras", p.torque_extras);
  v("authors_yaw", p.authors_yaw);
  v("k_psi1", p.k_psi1, nonneg());
  v("k_psi2", p.k_psi2, nonneg());
}
template <class V>
void visit(V& v, sitl::ProcedureParams& p) {
  v("enabled", p.enabled);
  v("hover_duration", p.hover_duration, range(0.1, 600.0));
  v("start", p.start, finite());
  v("start_height", p.start_height, range(0.0, 100.0));
  v("hover_point", p.hover_point, finite());
  v("hover_integrates", p.hover_integrates);
  v("hover_reference", p.hover_reference, finite());
  v("hover_u0", p.hover_u0, finite());
  v("position_rate", p.position_rate, range(1e-3, 1e5));
  v.section("px4", p.px4);
}
template <class V>
void visit(V& v, SitlReplicaParams& p) {
  v("enabled", p.enabled);
  v("preset", p.preset);
  v.choice("estimator", p.pipeline.estimator_truth, kSitlEstimators);
  v.choice("delays", p.delays, kSitlDelays);
  v.choice("rates", p.rates, kSitlRates);
  v.choice("mixer", p.pipeline.allocation, kSitlMixers);
  v.choice("output_path", p.pipeline.output_stage, kSitlOutputs);
  v("one_step_latency", p.one_step_latency);
  v("sim_step", p.pipeline.sim_step, range(1e-4, 1.0));
  v("sim_step_jitter", p.pipeline.sim_step_jitter, nonneg());
  v("lpe_interval", p.pipeline.lpe_interval, range(0.0, 1.0));
  v("controller_interval", p.pipeline.controller_interval, range(0.0, 1.0));
  v("gps_driver_sleep", p.pipeline.gps_driver.sleep, range(1e-3, 10.0));
  v("hover_thrust", p.pipeline.hover_thrust, positive());
  v.section("output_clock", p.pipeline.output_clock);
  v.section("sensors", p.pipeline.sensors);
  v.section("lpe", p.pipeline.lpe);
  v.section("attitude", p.pipeline.attitude);
  v.section("output", p.pipeline.output);
  v.section("code", p.code);
  v.section("procedure", p.procedure);
}

/// `sitl:` — the preset (2019 | 2020) fills every key first; the other keys override it.
void read_sitl(Reader& r, SitlReplicaParams& p) {
  const ConfigNode* c = r.get("sitl");
  if (!c) return;
  if (c->kind == ConfigNode::Kind::kMap) {
    if (const ConfigNode* pr = c->find("preset")) {
      const std::string name = node_to_string(*pr, "sitl.preset");
      if (name == "2019")
        p = sitl::sitl_preset_2019();
      else if (name == "2020")
        p = sitl::sitl_preset_2020();
      else if (!name.empty())
        bad(*pr, "sitl.preset", "one of 2019, 2020");
    }
  }
  Reader sub(*c, "sitl", r.locations());
  visit(sub, p);
  sub.finish();
  // jMAVSim's fixed-rate steps stay ordered only while the largest latency is below a step.
  const double jitter_max = p.pipeline.sim_step / std::sqrt(6.0);
  if (p.pipeline.sim_step_jitter >= jitter_max) {
    const ConfigNode* n = c->find("sim_step_jitter");
    if (!n) n = c->find("sim_step");
    bad(n ? *n : *c, "sitl.sim_step_jitter",
        "a number below sitl.sim_step / sqrt(6) = " + std::to_string(jitter_max) + " s");
  }
}

}  // namespace dobibs::schema

#include "dobibs/core/vehicle.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "dobibs/core/allocation.hpp"

namespace dobibs {

double RotorParams::max_speed() const {
  return thrust_coefficient > 0.0 ? std::sqrt(max_thrust / thrust_coefficient) : 0.0;
}

namespace {

struct LayoutEntry {
  double angle_deg;  // from b1 towards b2 (clockwise seen from above)
  int spin;          // +1 ccw, -1 cw
};

// PX4-Autopilot src/lib/mixer/multi_tables.py (quad_x, quad_plus, hex_x, hex_plus, octa_x):
// the same angles, spins and rotor order.
const std::vector<LayoutEntry>& layout_table(RotorLayout l) {
  static const std::vector<LayoutEntry> quad_x{{45, 1}, {-135, 1}, {-45, -1}, {135, -1}};
  static const std::vector<LayoutEntry> quad_plus{{90, 1}, {-90, 1}, {0, -1}, {180, -1}};
  static const std::vector<LayoutEntry> hexa_x{{90, -1}, {-90, 1}, {-30, -1},
                                               {150, 1}, {30, 1},  {-150, -1}};
  static const std::vector<LayoutEntry> hexa_plus{{0, -1}, {180, 1}, {-120, -1},
                                                  {60, 1}, {-60, 1}, {120, -1}};
  static const std::vector<LayoutEntry> octo_x{{22.5, -1}, {-157.5, -1}, {67.5, 1},   {157.5, 1},
                                               {-22.5, 1}, {-112.5, 1},  {-67.5, -1}, {112.5, -1}};
  switch (l) {
    case RotorLayout::kQuadX:
      return quad_x;
    case RotorLayout::kQuadPlus:
      return quad_plus;
    case RotorLayout::kHexaX:
      return hexa_x;
    case RotorLayout::kHexaPlus:
      return hexa_plus;
    case RotorLayout::kOctoX:
      return octo_x;
  }
  return quad_x;
}

/// cos/sin of an angle in degrees, exact at the values where they are 0, +-1/2 or +-1 (so that
/// a plus layout has exact zeros rather than 6e-17).
double snap(double x) {
  for (double e : {0.0, 0.5, -0.5, 1.0, -1.0})
    if (std::abs(x - e) < 1e-15) return e;
  return x;
}

}  // namespace

const char* to_string(RotorLayout layout) {
  switch (layout) {
    case RotorLayout::kQuadX:
      return "quad_x";
    case RotorLayout::kQuadPlus:
      return "quad_plus";
    case RotorLayout::kHexaX:
      return "hexa_x";
    case RotorLayout::kHexaPlus:
      return "hexa_plus";
    case RotorLayout::kOctoX:
      return "octo_x";
  }
  return "?";
}

std::vector<RotorParams> layout_rotors(RotorLayout layout, double L, const RotorParams& rotor) {
  std::vector<RotorParams> out;
  const auto& table = layout_table(layout);
  // quad_x exactly as Mixer: r = (L / sqrt 2) [+-1, +-1, 0].
  const double a = L / std::sqrt(2.0);
  for (const LayoutEntry& e : table) {
    RotorParams r = rotor;
    if (layout == RotorLayout::kQuadX) {
      r.position = Vec3(e.angle_deg == 45 || e.angle_deg == -45 ? a : -a,
                        e.angle_deg == 45 || e.angle_deg == 135 ? a : -a, 0.0);
    } else {
      const double phi = e.angle_deg * M_PI / 180.0;
      r.position = Vec3(L * snap(std::cos(phi)), L * snap(std::sin(phi)), 0.0);
    }
    r.axis = Vec3(0.0, 0.0, -1.0);
    r.spin = e.spin;
    out.push_back(r);
  }
  return out;
}

VehicleModel quad_x_vehicle(double mass, const Vec3& J, double gravity, double arm_length,
                            double max_rotor_thrust, double max_reaction_torque,
                            double time_constant) {
  VehicleModel v;
  v.mass = mass;
  v.gravity = gravity;
  v.inertia = J.asDiagonal();
  RotorParams r;
  r.max_thrust = max_rotor_thrust;
  r.min_thrust = 0.0;
  r.torque_ratio = max_reaction_torque / max_rotor_thrust;  // c, as the Mixer computed it
  r.time_constant = time_constant;
  v.rotors = layout_rotors(RotorLayout::kQuadX, arm_length, r);
  return v;
}

void check_inertia(const Mat3& J, const std::string& name) {
  if (!J.allFinite()) throw VehicleError(name + ": expected finite values");
  const double scale = J.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) throw VehicleError(name + ": expected a positive definite matrix, got 0");
  if ((J - J.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    std::ostringstream s;
    s.precision(17);
    s << name << ": expected a symmetric matrix (J = J^T), got J(0,1) = " << J(0, 1)
      << " vs J(1,0) = " << J(1, 0) << ", J(0,2) = " << J(0, 2) << " vs J(2,0) = " << J(2, 0)
      << ", J(1,2) = " << J(1, 2) << " vs J(2,1) = " << J(2, 1);
    throw VehicleError(s.str());
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (J + J.transpose()));
  const Vec3 lambda = eig.eigenvalues();
  if (!(lambda.minCoeff() > 1e-12 * scale)) {
    std::ostringstream s;
    s << name << ": expected a positive definite matrix, got principal moments "
      << lambda.transpose() << " kg m^2";
    throw VehicleError(s.str());
  }
}

void check_vehicle(const VehicleModel& v) {
  if (!(v.mass > 0.0) || !std::isfinite(v.mass))
    throw VehicleError("mass: expected a positive number of kg");
  if (!(v.gravity > 0.0) || !std::isfinite(v.gravity))
    throw VehicleError("gravity: expected a positive number of m/s^2");
  check_inertia(v.inertia);
  if (v.motor == MotorModel::kIdeal) return;  // no rotors: (T, tau) act exactly
  const int n = v.rotor_count();
  if (n < 4 || n > kMaxRotors)
    throw VehicleError("rotors: expected 4 to " + std::to_string(kMaxRotors) +
                       " rotors (fewer cannot produce independent thrust, roll, pitch and yaw), "
                       "got " +
                       std::to_string(n));
  const bool need_kf = v.motor == MotorModel::kRotorSpeed || v.aero.rotor_terms();
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = v.rotors[static_cast<std::size_t>(i)];
    const std::string k = "rotors[" + std::to_string(i) + "]";
    if (!r.position.allFinite()) throw VehicleError(k + ".position: expected finite values");
    if (!(std::abs(r.axis.norm() - 1.0) < 1e-9))
      throw VehicleError(k + ".axis: expected a unit vector, got norm " +
                         std::to_string(r.axis.norm()));
    if (r.spin != 1 && r.spin != -1) throw VehicleError(k + ".spin: expected ccw (+1) or cw (-1)");
    if (!(r.max_thrust > 0.0) || !std::isfinite(r.max_thrust))
      throw VehicleError(k + ".max_thrust: expected a positive number of N");
    if (!(r.min_thrust >= 0.0 && r.min_thrust < r.max_thrust))
      throw VehicleError(k + ".min_thrust: expected 0 <= min_thrust < max_thrust");
    if (!(r.torque_ratio >= 0.0) || !std::isfinite(r.torque_ratio))
      throw VehicleError(k + ".torque_ratio: expected k_m / k_f >= 0 [m]");
    if (!(r.time_constant > 0.0) || !std::isfinite(r.time_constant))
      throw VehicleError(k + ".time_constant: expected a positive number of s");
    if (!(r.time_constant_down >= 0.0) || !std::isfinite(r.time_constant_down))
      throw VehicleError(k + ".time_constant_down: expected >= 0 s (0: time_constant)");
    if (need_kf && !(r.thrust_coefficient > 0.0 && std::isfinite(r.thrust_coefficient)))
      throw VehicleError(k + ".thrust_coefficient: expected k_f > 0 [N s^2/rad^2] (the " +
                         std::string(v.motor == MotorModel::kRotorSpeed
                                         ? "rotor_speed motor model"
                                         : "rotor-speed aerodynamic terms") +
                         " need the rotor speed)");
  }
  const Allocation alloc(v.rotors);  // rank, conditioning, zero-torque thrust range
  const double mg = v.mass * v.gravity;
  if (alloc.zero_torque_thrust_max() < mg) {
    std::ostringstream s;
    s << "rotors: cannot lift the vehicle: at most " << alloc.zero_torque_thrust_max()
      << " N of thrust with zero torque, m g = " << mg << " N";
    throw VehicleError(s.str());
  }
  if (alloc.zero_torque_thrust_min() > mg) {
    std::ostringstream s;
    s << "rotors: cannot hover: at least " << alloc.zero_torque_thrust_min()
      << " N of thrust with zero torque (min_thrust), m g = " << mg << " N";
    throw VehicleError(s.str());
  }
  const ControlAuthority a = alloc.authority(mg);
  static const char* const kAxis[3] = {"roll", "pitch", "yaw"};
  for (int k = 0; k < 3; ++k) {
    const double scale = 1e-9 * mg;
    if (!(a.torque_max[k] > scale) || !(a.torque_min[k] < -scale)) {
      std::ostringstream s;
      s << "rotors: at hover thrust (" << mg << " N) the rotors cannot produce "
        << (a.torque_max[k] > scale ? "a negative " : "a positive ") << kAxis[k]
        << " torque within their limits (attainable " << kAxis[k] << " torque [" << a.torque_min[k]
        << ", " << a.torque_max[k] << "] N m)";
      throw VehicleError(s.str());
    }
  }
}

}  // namespace dobibs

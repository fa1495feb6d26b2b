// Tests of model/rigid_body_dynamics.hpp: eq (7) with eq (4) inverted, conservation laws of the
// clang-format off
#include "support/eigen_no_malloc.hpp"  // must come before any Eigen header
// clang-format on
// torque-free rigid body, the symmetric-top solution, and the motor lag.
#include "quadctl/model/rigid_body_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/scalar_types.hpp"
#include "support/rk4.hpp"

namespace quadctl {
namespace {

using quadctl_test::round_off;

template <typename Scalar>
class RigidBodyDynamicsTest : public ::testing::Test {};
TYPED_TEST_SUITE(RigidBodyDynamicsTest, quadctl_test::Scalars, quadctl_test::ScalarName);

template <typename S>
using V12 = Eigen::Matrix<S, 12, 1>;

template <typename S>
RigidBodyState<S> unpack(const V12<S>& x) {
  RigidBodyState<S> st;
  st.position = x.template segment<3>(0);
  st.velocity = x.template segment<3>(3);
  st.euler = x.template segment<3>(6);
  st.body_rate = x.template segment<3>(9);
  return st;
}

template <typename S>
V12<S> pack(const RigidBodyDerivative<S>& d) {
  V12<S> out;
  out << d.velocity, d.acceleration, d.euler_rate, d.body_acceleration;
  return out;
}

TYPED_TEST(RigidBodyDynamicsTest, HoverIsAnEquilibrium) {
  using S = TypeParam;
  const RigidBodyParams<S> p;
  RigidBodyState<S> s;
  s.position = Vector3<S>(S(0.5), S(1), S(2));
  s.euler[2] = S(1.2);
  Wrench<S> w;
  w.thrust = p.mass * p.gravity;
  const RigidBodyDerivative<S> d = rigid_body_dynamics(s, w, p);
  EXPECT_LE(pack(d).cwiseAbs().maxCoeff(), S(4) * round_off<S>());
  EXPECT_FALSE(d.euler_singular);
  // An external force equal to the weight with zero thrust also balances.
  ExternalWrench<S> lift;
  lift.force = Vector3<S>(S(0), S(0), p.mass * p.gravity);
  w.thrust = S(0);
  EXPECT_LE(rigid_body_dynamics(s, w, p, lift).acceleration.norm(), S(4) * round_off<S>());
}

TYPED_TEST(RigidBodyDynamicsTest, MatchesEquation7ComponentByComponent) {
  using S = TypeParam;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RigidBodyParams<S> p;
  p.mass = S(1.2);
  p.inertia = Vector3<S>(S(2e-3), S(3e-3), S(5e-3));
  for (int i = 0; i < 200; ++i) {
    RigidBodyState<S> s;
    s.euler = Vector3d(u(rng), u(rng), 3 * u(rng)).template cast<S>();
    s.body_rate = Vector3d(4 * u(rng), 4 * u(rng), 4 * u(rng)).template cast<S>();
    Wrench<S> w;
    w.thrust = S(12 + 4 * u(rng));
    w.torque = Vector3d(0.02 * u(rng), 0.02 * u(rng), 0.01 * u(rng)).template cast<S>();
    ExternalWrench<S> ext;
    ext.force = Vector3d(u(rng), u(rng), u(rng)).template cast<S>();
    ext.torque = Vector3d(1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng)).template cast<S>();
    const RigidBodyDerivative<S> d = rigid_body_dynamics(s, w, p, ext);
    // m eta_ddot = F R a3 - m g a3 + f_ext, with R from the library's eq (3) (tested elsewhere).
    const Vector3d r_a3 = rotation_zxy(s.euler).col(2).template cast<double>();
    const Vector3d acc =
        (double(w.thrust) * r_a3 + ext.force.template cast<double>()) / double(p.mass) -
        Vector3d(0, 0, double(p.gravity));
    EXPECT_LE((d.acceleration.template cast<double>() - acc).norm(), 1e3 * double(round_off<S>()));
    // Euler's equations written out: Ix p_dot = tau_x + (Iy - Iz) q r, etc.
    const double ix = p.inertia[0], iy = p.inertia[1], iz = p.inertia[2];
    const double pp = s.body_rate[0], q = s.body_rate[1], r = s.body_rate[2];
    const Vector3d tau = (w.torque + ext.torque).template cast<double>();
    const Vector3d omega_dot((tau[0] + (iy - iz) * q * r) / ix, (tau[1] + (iz - ix) * pp * r) / iy,
                             (tau[2] + (ix - iy) * pp * q) / iz);
    EXPECT_LE((d.body_acceleration.template cast<double>() - omega_dot).norm(),
              1e2 * double(round_off<S>()) * (1.0 + omega_dot.norm()));
    // Kinematics: T(phi, theta) * euler_rate = body rate, eq (4).
    EXPECT_LE((body_rate_from_euler_rate(s.euler, d.euler_rate) - s.body_rate).norm(),
              S(100) * round_off<S>());
    EXPECT_EQ(d.velocity, s.velocity);
  }
}

TYPED_TEST(RigidBodyDynamicsTest, TorqueFreeBodyConservesAngularMomentumAndEnergy) {
  using S = TypeParam;
  RigidBodyParams<S> p;
  p.inertia = Vector3<S>(S(2e-3), S(3e-3), S(5e-3));  // asymmetric: non-trivial motion
  Wrench<S> w;
  w.thrust = p.mass * p.gravity;
  V12<S> x = V12<S>::Zero();
  x.template segment<3>(9) = Vector3<S>(S(0.4), S(-0.3), S(3.0));  // mostly about z
  auto rhs = [&](S, const V12<S>& state) { return pack(rigid_body_dynamics(unpack(state), w, p)); };
  const Vector3<S> omega0 = x.template segment<3>(9);
  const S momentum0 = p.inertia.cwiseProduct(omega0).norm();
  const S energy0 = rotational_energy(omega0, p.inertia);
  const Vector3<S> world_momentum0 = p.inertia.cwiseProduct(omega0);  // R = I at t = 0
  S worst_momentum = 0, worst_energy = 0, worst_world = 0, max_change = 0;
  quadctl_test::rk4_integrate(rhs, S(0), x, S(1e-3), 3000, [&](S, const V12<S>& state) {
    const RigidBodyState<S> st = unpack(state);
    const Vector3<S> h = p.inertia.cwiseProduct(st.body_rate);
    worst_momentum = std::max(worst_momentum, std::abs(h.norm() - momentum0) / momentum0);
    worst_energy = std::max(
        worst_energy, std::abs(rotational_energy(st.body_rate, p.inertia) - energy0) / energy0);
    // The world-frame angular momentum R J Omega is constant too: checks eq (4)'s inverse.
    worst_world =
        std::max(worst_world, (rotation_zxy(st.euler) * h - world_momentum0).norm() / momentum0);
    max_change = std::max(max_change, (st.body_rate - omega0).norm());
  });
  const S tol = std::is_same<S, float>::value ? S(1e-4) : S(1e-9);
  EXPECT_LE(worst_momentum, tol);
  EXPECT_LE(worst_energy, tol);
  EXPECT_LE(worst_world, S(10) * tol);
  EXPECT_GT(max_change, S(0.1));  // the rates really moved: the test is not trivial
}

TYPED_TEST(RigidBodyDynamicsTest, SymmetricTopPrecessesAtTheAnalyticRate) {
  // Ix = Iy = I: r is constant and (p, q) rotates at lambda = (Iz - I)/I * r, so
  // p = p0 cos(lambda t), q = p0 sin(lambda t). This fixes the sign of Omega x J Omega, which
  // the conservation laws cannot see.
  using S = TypeParam;
  const RigidBodyParams<S> p;  // Ix = Iy = 3.2e-3, Iz = 5e-3
  Wrench<S> w;
  w.thrust = p.mass * p.gravity;
  const S p0 = S(0.5), r0 = S(2.0);
  V12<S> x = V12<S>::Zero();
  x.template segment<3>(9) = Vector3<S>(p0, S(0), r0);
  auto rhs = [&](S, const V12<S>& state) { return pack(rigid_body_dynamics(unpack(state), w, p)); };
  const int steps = 2000;
  const S h = S(1e-3);
  const V12<S> end = quadctl_test::rk4_integrate(rhs, S(0), x, h, steps);
  const double lambda = (double(p.inertia[2]) - double(p.inertia[0])) / double(p.inertia[0]) * r0;
  const double t = double(h) * steps;
  const Vector3d expected(p0 * std::cos(lambda * t), p0 * std::sin(lambda * t), r0);
  EXPECT_LE((end.template segment<3>(9).template cast<double>() - expected).norm(),
            (std::is_same<S, float>::value ? 1e-4 : 1e-9));
}

TYPED_TEST(RigidBodyDynamicsTest, FlagsTheEulerSingularityAndStaysFinite) {
  using S = TypeParam;
  RigidBodyState<S> s;
  s.euler[0] = S(1.5707963267948966);
  s.body_rate = Vector3<S>(S(0.1), S(0.2), S(0.3));
  const RigidBodyDerivative<S> d = rigid_body_dynamics(s, Wrench<S>{}, RigidBodyParams<S>{});
  EXPECT_TRUE(d.euler_singular);
  EXPECT_TRUE(pack(d).allFinite());
}

TYPED_TEST(RigidBodyDynamicsTest, StateConversionsRoundTrip) {
  using S = TypeParam;
  State<S> s;
  s.position = Vector3<S>(S(1), S(2), S(3));
  s.velocity = Vector3<S>(S(-1), S(0.5), S(0.2));
  s.euler = Vector3<S>(S(0.4), S(-0.3), S(2.0));
  s.euler_rate = Vector3<S>(S(1.5), S(-0.7), S(0.9));
  const RigidBodyState<S> rb = to_rigid_body_state(s);
  EXPECT_LE((rb.body_rate - body_rate_from_euler_rate(s.euler, s.euler_rate)).norm(), S(0));
  const State<S> back = to_state(rb);
  EXPECT_EQ(back.position, s.position);
  EXPECT_EQ(back.velocity, s.velocity);
  EXPECT_EQ(back.euler, s.euler);
  EXPECT_LE((back.euler_rate - s.euler_rate).norm(), S(20) * round_off<S>());
}

TYPED_TEST(RigidBodyDynamicsTest, MotorLagIsFirstOrderTowardsTheClippedCommand) {
  using S = TypeParam;
  RotorParams<S> rotor;
  rotor.min_speed = S(1000);
  rotor.max_speed = S(7000);
  const Vector4<S> speed(S(4000), S(4000), S(4000), S(4000));
  const Vector4<S> command(S(5000), S(9000), S(500), std::numeric_limits<S>::quiet_NaN());
  // Ideal motors: no dynamics.
  rotor.time_constant = S(0);
  EXPECT_EQ(motor_speed_derivative(speed, command, rotor), Vector4<S>::Zero());
  rotor.time_constant = S(0.02);
  const Vector4<S> d = motor_speed_derivative(speed, command, rotor);
  EXPECT_NEAR(d[0], S(1000 / 0.02), S(1e-2));
  EXPECT_NEAR(d[1], S(3000 / 0.02), S(1e-2));   // clipped to max_speed
  EXPECT_NEAR(d[2], S(-3000 / 0.02), S(1e-2));  // clipped to min_speed
  EXPECT_NEAR(d[3], S(-3000 / 0.02), S(1e-2));  // NaN command -> min_speed, never NaN
  // Integrated, the speed approaches the command as 1 - exp(-t/tau).
  using V4 = Vector4<S>;
  const V4 cmd = V4::Constant(S(5000));
  const V4 end = quadctl_test::rk4_integrate(
      [&](S, const V4& w) { return motor_speed_derivative(w, cmd, rotor); }, S(0), speed, S(1e-3),
      20);
  EXPECT_NEAR(end[0], S(4000 + 1000 * (1 - std::exp(-1.0))), S(0.05));
}

TYPED_TEST(RigidBodyDynamicsTest, NoHeapAllocation) {
  using S = TypeParam;
  RigidBodyState<S> s;
  s.body_rate = Vector3<S>(S(1), S(2), S(3));
  Wrench<S> w;
  w.thrust = S(9.8);
  const RigidBodyParams<S> p;
  RotorParams<S> rotor;
  rotor.time_constant = S(0.02);
  RigidBodyDerivative<S> d;
  Vector4<S> motor = Vector4<S>::Zero();
  S energy = 0;
  State<S> st;
  const int allocations = quadctl_test::eigen_allocations_during([&] {
    d = rigid_body_dynamics(s, w, p);
    motor = motor_speed_derivative(motor, Vector4<S>(Vector4<S>::Constant(S(4000))), rotor);
    energy = rotational_energy(s.body_rate, p.inertia);
    st = to_state(s);
    s = to_rigid_body_state(st);
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(pack(d).allFinite() && motor.allFinite() && std::isfinite(energy));
}

}  // namespace
}  // namespace quadctl

// Tests of model/reduced_dynamics.hpp: eqs (8)-(13), hover, and how far the design model is from
// clang-format off
#include "support/eigen_no_malloc.hpp"  // must come before any Eigen header
// clang-format on
// the full model of eq (7) (second-order small at small angles, measurable at 30 degrees).
#include "quadctl/model/reduced_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "model/scalar_types.hpp"
#include "quadctl/model/rigid_body_dynamics.hpp"
#include "support/rk4.hpp"

namespace quadctl {
namespace {

using quadctl_test::reference_tol;
using quadctl_test::round_off;

template <typename Scalar>
class ReducedDynamicsTest : public ::testing::Test {};
TYPED_TEST_SUITE(ReducedDynamicsTest, quadctl_test::Scalars, quadctl_test::ScalarName);

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TYPED_TEST(ReducedDynamicsTest, MatchesEquations8To13) {
  using S = TypeParam;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RigidBodyParams<S> p;
  p.mass = S(1.3);
  p.inertia = Vector3<S>(S(2e-3), S(3e-3), S(5e-3));
  const double m = p.mass, g = p.gravity, ix = p.inertia[0], iy = p.inertia[1], iz = p.inertia[2];
  for (int i = 0; i < 200; ++i) {
    State<S> s;
    s.position = Vector3d(u(rng), u(rng), u(rng)).template cast<S>();
    s.velocity = Vector3d(u(rng), u(rng), u(rng)).template cast<S>();
    s.euler = Vector3d(u(rng), u(rng), 3 * u(rng)).template cast<S>();
    s.euler_rate = Vector3d(3 * u(rng), 3 * u(rng), 3 * u(rng)).template cast<S>();
    Wrench<S> w;
    w.thrust = S(10 + 5 * u(rng));
    w.torque = Vector3d(0.05 * u(rng), 0.05 * u(rng), 0.01 * u(rng)).template cast<S>();
    const State<S> d = reduced_dynamics(s, w, p);
    const double f = w.thrust, ph = s.euler[0], th = s.euler[1], ps = s.euler[2];
    const double pd = s.euler_rate[0], td = s.euler_rate[1], sd = s.euler_rate[2];
    const double tol = reference_tol<S>() * 100;
    EXPECT_EQ(d.position, s.velocity);
    EXPECT_EQ(d.euler, s.euler_rate);
    // (8)-(10)
    EXPECT_NEAR(d.velocity[0],
                f / m * (std::sin(th) * std::cos(ps) + std::sin(ph) * std::cos(th) * std::sin(ps)),
                tol);
    EXPECT_NEAR(d.velocity[1],
                f / m * (std::sin(th) * std::sin(ps) - std::sin(ph) * std::cos(th) * std::cos(ps)),
                tol);
    EXPECT_NEAR(d.velocity[2], f / m * std::cos(ph) * std::cos(th) - g, tol);
    // (11)-(13), with the corrected ratio of (13): (Ix - Iy)/Iz.
    EXPECT_NEAR(d.euler_rate[0], (iy - iz) / ix * td * sd + w.torque[0] / ix, tol * 100);
    EXPECT_NEAR(d.euler_rate[1], (iz - ix) / iy * pd * sd + w.torque[1] / iy, tol * 100);
    EXPECT_NEAR(d.euler_rate[2], (ix - iy) / iz * pd * td + w.torque[2] / iz, tol * 100);
  }
}

TYPED_TEST(ReducedDynamicsTest, HoverIsAnEquilibriumAtAnyHeading) {
  using S = TypeParam;
  const RigidBodyParams<S> p;
  for (const S yaw : {S(0), S(0.7), S(-2.5)}) {
    State<S> s;
    s.position = Vector3<S>(S(1), S(-2), S(3));
    s.euler[2] = yaw;
    Wrench<S> w;
    w.thrust = p.mass * p.gravity;
    const State<S> d = reduced_dynamics(s, w, p);
    EXPECT_LE(d.position.norm() + d.euler.norm() + d.euler_rate.norm(), S(0));
    EXPECT_LE(d.velocity.norm(), S(4) * round_off<S>());
  }
  // Off hover: excess thrust accelerates straight up; positive roll pushes along -y, eq (9).
  State<S> s;
  Wrench<S> w;
  w.thrust = S(1.1) * p.mass * p.gravity;
  EXPECT_NEAR(reduced_dynamics(s, w, p).velocity[2], S(0.1) * p.gravity, S(1e-5));
  s.euler[0] = S(0.1);
  w.thrust = p.mass * p.gravity;
  EXPECT_LT(reduced_dynamics(s, w, p).velocity[1], S(0));
}

// Euler-angle acceleration of the FULL model, eq (7) with eq (4):
// Theta_ddot = T^-1 (Omega_dot - T_dot Theta_dot), T_dot written out here independently.
template <typename S>
Vector3d full_model_euler_acceleration(const State<S>& s, const Wrench<S>& w,
                                       const RigidBodyParams<S>& p) {
  const RigidBodyDerivative<S> d = rigid_body_dynamics(to_rigid_body_state(s), w, p);
  const double ph = s.euler[0], th = s.euler[1];
  const double pd = s.euler_rate[0], td = s.euler_rate[1];
  Matrix3d t_dphi, t_dtheta;
  t_dphi << 0, 0, std::sin(ph) * std::sin(th), 0, 0, std::cos(ph), 0, 0,
      -std::sin(ph) * std::cos(th);
  t_dtheta << -std::sin(th), 0, -std::cos(ph) * std::cos(th), 0, 0, 0, std::cos(th), 0,
      -std::cos(ph) * std::sin(th);
  const Matrix3d t_dot = t_dphi * pd + t_dtheta * td;
  const Vector3d euler = s.euler.template cast<double>();
  const Matrix3d t = euler_rate_matrix(euler);
  return t.inverse() * (d.body_acceleration.template cast<double>() -
                        t_dot * s.euler_rate.template cast<double>());
}

template <typename S>
struct Comparison {
  double difference;  // |Theta_ddot_full - Theta_ddot_reduced|
  double magnitude;   // |Theta_ddot_reduced|
};

// State at scale eps: angles eps * a, rates eps * b, torque eps * I .* c.
template <typename S>
Comparison<S> compare_at(double eps, const RigidBodyParams<S>& p) {
  State<S> s;
  s.euler = (eps * Vector3d(1.0, -0.8, 0.5)).template cast<S>();
  s.euler_rate = (eps * Vector3d(1.0, 0.7, -0.5)).template cast<S>();
  Wrench<S> w;
  w.thrust = p.mass * p.gravity;
  w.torque = (eps * Vector3d(1.0, -1.0, 0.5)).template cast<S>().cwiseProduct(p.inertia);
  const State<S> reduced = reduced_dynamics(s, w, p);
  const Vector3d full = full_model_euler_acceleration(s, w, p);
  // The translational equations (8)-(10) are the full model's exactly.
  const RigidBodyDerivative<S> d = rigid_body_dynamics(to_rigid_body_state(s), w, p);
  EXPECT_LE((d.acceleration - reduced.velocity).cwiseAbs().maxCoeff(), S(0));
  return {(full - reduced.euler_rate.template cast<double>()).norm(),
          reduced.euler_rate.template cast<double>().norm()};
}

TYPED_TEST(ReducedDynamicsTest, EqualsFullModelToSecondOrderAtSmallAngles) {
  using S = TypeParam;
  RigidBodyParams<S> p;
  p.inertia = Vector3<S>(S(2e-3), S(3e-3), S(5e-3));
  // The models agree to first order; the difference is O(eps^2): halving eps quarters it.
  for (const double eps : {0.04, 0.02, 0.01}) {
    const double d1 = compare_at(eps, p).difference;
    const double d2 = compare_at(eps / 2, p).difference;
    EXPECT_NEAR(d1 / d2, 4.0, 0.25) << "eps = " << eps;
    EXPECT_LE(d1, 5.0 * eps * eps) << "eps = " << eps;
    EXPECT_LE(d1, 0.1 * compare_at(eps, p).magnitude);
  }
}

TYPED_TEST(ReducedDynamicsTest, DiffersMeasurablyFromFullModelAt30Degrees) {
  using S = TypeParam;
  const RigidBodyParams<S> p;
  // Instantaneous: roll = pitch = 30 deg, rates ~0.5 rad/s, torque giving ~1 rad/s^2.
  State<S> s;
  s.euler = Vector3d(30 * kDeg, 30 * kDeg, 10 * kDeg).template cast<S>();
  s.euler_rate = Vector3d(0.5, -0.4, 0.3).template cast<S>();
  Wrench<S> w;
  w.thrust = p.mass * p.gravity;
  w.torque = Vector3d(1.0, -1.0, 0.5).template cast<S>().cwiseProduct(p.inertia);
  const State<S> reduced = reduced_dynamics(s, w, p);
  const Vector3d full = full_model_euler_acceleration(s, w, p);
  const double relative = (full - reduced.euler_rate.template cast<double>()).norm() / full.norm();
  std::printf(
      "[30 deg] Euler acceleration full = (%.4f, %.4f, %.4f), reduced = (%.4f, %.4f, "
      "%.4f) rad/s^2, relative difference %.1f %%\n",
      full[0], full[1], full[2], double(reduced.euler_rate[0]), double(reduced.euler_rate[1]),
      double(reduced.euler_rate[2]), 100 * relative);
  ::testing::Test::RecordProperty("relative_euler_acceleration_difference",
                                  std::to_string(relative));
  EXPECT_GT(relative, 0.2);

  // Over time: release from 30 deg roll and pitch at hover thrust with the rates above and no
  // torque; integrate both models for 1 s (RK4, 1 ms) and compare the attitude.
  using V12 = Eigen::Matrix<double, 12, 1>;
  const RigidBodyParamsd pd;
  Wrenchd hover;
  hover.thrust = pd.mass * pd.gravity;
  auto reduced_rhs = [&](double, const V12& x) {
    Stated st;
    st.position = x.segment<3>(0);
    st.velocity = x.segment<3>(3);
    st.euler = x.segment<3>(6);
    st.euler_rate = x.segment<3>(9);
    const Stated dx = reduced_dynamics(st, hover, pd);
    V12 out;
    out << dx.position, dx.velocity, dx.euler, dx.euler_rate;
    return out;
  };
  auto full_rhs = [&](double, const V12& x) {
    RigidBodyState<double> st;
    st.position = x.segment<3>(0);
    st.velocity = x.segment<3>(3);
    st.euler = x.segment<3>(6);
    st.body_rate = x.segment<3>(9);
    const RigidBodyDerivative<double> dx = rigid_body_dynamics(st, hover, pd);
    V12 out;
    out << dx.velocity, dx.acceleration, dx.euler_rate, dx.body_acceleration;
    return out;
  };
  const Vector3d euler0(30 * kDeg, 30 * kDeg, 10 * kDeg), rate0(0.5, -0.4, 0.3);
  V12 xr, xf;
  xr << Vector3d::Zero(), Vector3d::Zero(), euler0, rate0;
  xf << Vector3d::Zero(), Vector3d::Zero(), euler0, body_rate_from_euler_rate(euler0, rate0);
  xr = quadctl_test::rk4_integrate(reduced_rhs, 0.0, xr, 1e-3, 1000);
  xf = quadctl_test::rk4_integrate(full_rhs, 0.0, xf, 1e-3, 1000);
  const Vector3d attitude_gap = (xf.segment<3>(6) - xr.segment<3>(6)) / kDeg;
  const double position_gap = (xf.segment<3>(0) - xr.segment<3>(0)).norm();
  std::printf(
      "[30 deg, 1 s] attitude difference (%.2f, %.2f, %.2f) deg, position difference "
      "%.1f mm\n",
      attitude_gap[0], attitude_gap[1], attitude_gap[2], 1e3 * position_gap);
  ::testing::Test::RecordProperty("attitude_difference_deg_after_1s",
                                  std::to_string(attitude_gap.norm()));
  EXPECT_GT(attitude_gap.norm(), 1.0);
}

TYPED_TEST(ReducedDynamicsTest, NoHeapAllocation) {
  using S = TypeParam;
  State<S> s;
  s.euler_rate = Vector3<S>(S(1), S(2), S(3));
  Wrench<S> w;
  w.thrust = S(9.8);
  const RigidBodyParams<S> p;
  State<S> d;
  const int allocations =
      quadctl_test::eigen_allocations_during([&] { d = reduced_dynamics(s, w, p); });
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(d.all_finite());
}

}  // namespace
}  // namespace quadctl

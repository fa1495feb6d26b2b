// Tests of model/params.hpp: defaults (the paper's Section 4), validation, payload.
#include "quadctl/model/params.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "model/scalar_types.hpp"

namespace quadctl {
namespace {

template <typename Scalar>
class ParamsTest : public ::testing::Test {};
TYPED_TEST_SUITE(ParamsTest, quadctl_test::Scalars, quadctl_test::ScalarName);

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TYPED_TEST(ParamsTest, DefaultsAreThePapersSection4Values) {
  using S = TypeParam;
  const RigidBodyParams<S> body;
  EXPECT_EQ(body.mass, S(1.0));
  EXPECT_EQ(body.inertia, Vector3<S>(S(3.2e-3), S(3.2e-3), S(5e-3)));
  EXPECT_EQ(body.gravity, S(9.8));
  const RotorParams<S> rotor;
  EXPECT_EQ(rotor.thrust_coefficient, S(1.23e-7));
  EXPECT_EQ(rotor.moment_coefficient, S(1.5e-8));
  EXPECT_EQ(rotor.arm_length, S(0.5));
  EXPECT_TRUE(body.check().ok());
  EXPECT_TRUE(rotor.check().ok());
  EXPECT_NO_THROW(body.validate());
  EXPECT_NO_THROW(rotor.validate());
  // Hover of the 1 kg vehicle is ~4463 rpm per motor (paper, Section 4) and fits the limits.
  const double hover = std::sqrt(double(body.mass) * double(body.gravity) /
                                 (4.0 * double(rotor.thrust_coefficient)));
  EXPECT_NEAR(hover, 4463.0, 1.0);
  EXPECT_GT(double(rotor.max_speed), hover);
  EXPECT_NEAR(4.0 * double(rotor.max_thrust_per_motor()), 2.5 * 9.8, 0.01);
}

TYPED_TEST(ParamsTest, RhoIsTheCorrectedInertiaRatios) {
  using S = TypeParam;
  RigidBodyParams<S> body;
  body.inertia = Vector3<S>(S(2), S(3), S(5));
  // Sec. 3.2 corrected: (Iy - Iz)/Ix, (Iz - Ix)/Iy, (Ix - Iy)/Iz.
  EXPECT_NEAR(body.rho()[0], S(-1.0), S(1e-6));
  EXPECT_NEAR(body.rho()[1], S(1.0), S(1e-6));
  EXPECT_NEAR(body.rho()[2], S(-0.2), S(1e-6));
}

// Every field that must be > 0 is rejected at 0, below 0 and at NaN, with a message naming the
// field, the expectation and the value; check() (non-throwing) reports the same.
template <typename Params, typename Scalar>
void expect_rejects(const char* field, const std::function<void(Params&, Scalar)>& set,
                    const std::vector<Scalar>& bad, const char* expectation) {
  for (const Scalar value : bad) {
    Params params;
    set(params, value);
    const ValidationError error = params.check();
    ASSERT_TRUE(error) << field << " = " << value;
    EXPECT_STREQ(error.field, field);
    try {
      params.validate();
      ADD_FAILURE() << "validate() accepted " << field << " = " << value;
    } catch (const InvalidArgument& e) {
      const std::string message = e.what();
      EXPECT_EQ(message, error.message());
      EXPECT_TRUE(contains(message, std::string("field `") + field + "`")) << message;
      EXPECT_TRUE(contains(message, std::string("expected ") + expectation)) << message;
      if (std::isnan(value)) {
        EXPECT_TRUE(contains(message, "nan")) << message;
      } else {
        char number[64];
        std::snprintf(number, sizeof(number), "got %.17g", double(value));
        EXPECT_TRUE(contains(message, number)) << message;
      }
    }
  }
}

TYPED_TEST(ParamsTest, RigidBodyValidateRejectsZeroNegativeAndNan) {
  using S = TypeParam;
  using P = RigidBodyParams<S>;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const std::vector<S> bad = {S(0), S(-1), S(-1e-3), nan, std::numeric_limits<S>::infinity()};
  const char* positive = "a finite value > 0";
  expect_rejects<P, S>(
      "mass", [](P& p, S v) { p.mass = v; }, bad, positive);
  expect_rejects<P, S>(
      "inertia.x", [](P& p, S v) { p.inertia[0] = v; }, bad, positive);
  expect_rejects<P, S>(
      "inertia.y", [](P& p, S v) { p.inertia[1] = v; }, bad, positive);
  expect_rejects<P, S>(
      "inertia.z", [](P& p, S v) { p.inertia[2] = v; }, bad, positive);
  expect_rejects<P, S>(
      "gravity", [](P& p, S v) { p.gravity = v; }, bad, positive);
}

TYPED_TEST(ParamsTest, RotorValidateRejectsZeroNegativeAndNan) {
  using S = TypeParam;
  using P = RotorParams<S>;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const std::vector<S> bad = {S(0), S(-2), nan};
  const char* positive = "a finite value > 0";
  expect_rejects<P, S>(
      "thrust_coefficient", [](P& p, S v) { p.thrust_coefficient = v; }, bad, positive);
  expect_rejects<P, S>(
      "moment_coefficient", [](P& p, S v) { p.moment_coefficient = v; }, bad, positive);
  expect_rejects<P, S>(
      "arm_length", [](P& p, S v) { p.arm_length = v; }, bad, positive);
  expect_rejects<P, S>(
      "max_speed", [](P& p, S v) { p.max_speed = v; }, bad, positive);
  // min_speed and time_constant may be zero (idle-free motors, ideal motors), not negative/NaN.
  const std::vector<S> bad_non_negative = {S(-1), nan};
  expect_rejects<P, S>(
      "min_speed", [](P& p, S v) { p.min_speed = v; }, bad_non_negative, "a finite value >= 0");
  expect_rejects<P, S>(
      "time_constant", [](P& p, S v) { p.time_constant = v; }, bad_non_negative,
      "a finite value >= 0");
  // max_speed must exceed min_speed.
  expect_rejects<P, S>(
      "max_speed", [](P& p, S v) { p.min_speed = S(3000), p.max_speed = v; }, {S(3000), S(2000)},
      "a value > min_speed");
  P ok;
  ok.min_speed = S(0);
  ok.time_constant = S(0);
  EXPECT_TRUE(ok.check().ok());
}

TYPED_TEST(ParamsTest, PayloadValidatesAndAddsMassAndInertia) {
  using S = TypeParam;
  using P = Payload<S>;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  expect_rejects<P, S>(
      "mass", [](P& p, S v) { p.mass = v; }, {S(0), S(-0.2), nan}, "a finite value > 0");
  expect_rejects<P, S>(
      "inertia.y", [](P& p, S v) { p.inertia[1] = v; }, {S(-1e-4), nan}, "a finite value >= 0");
  P payload;
  payload.inertia = Vector3<S>(S(1e-4), S(2e-4), S(3e-4));
  EXPECT_TRUE(payload.check().ok());
  const RigidBodyParams<S> body = with_payload(RigidBodyParams<S>{}, payload);
  EXPECT_NEAR(body.mass, S(1.2), S(1e-6));
  EXPECT_NEAR(body.inertia[0], S(3.3e-3), S(1e-8));
  EXPECT_NEAR(body.inertia[1], S(3.4e-3), S(1e-8));
  EXPECT_NEAR(body.inertia[2], S(5.3e-3), S(1e-8));
  EXPECT_EQ(body.gravity, S(9.8));
}

}  // namespace
}  // namespace quadctl

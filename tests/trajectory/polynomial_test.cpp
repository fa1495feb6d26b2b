#define EIGEN_RUNTIME_NO_MALLOC
#include "quadctl/trajectory/polynomial.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "trajectory/allocation_counter.hpp"
#include "trajectory/test_support.hpp"

namespace quadctl {
namespace {

using test::end_derivative;
using test::gauss_legendre;

// p(t) on two segments built from known monomials in normalised time, to check the chain rule.
// Segment 0: [1, 3], q(tau) = 1 + 2 tau + 3 tau^7 (x), -tau^4 (y). Segment 1: [3, 3.5], q = tau^5.
PiecewisePolynomial<double, 2> known_polynomial() {
  using C = PiecewisePolynomial<double, 2>::Coefficients;
  C a = C::Zero();
  a(0, 0) = 1;
  a(0, 1) = 2;
  a(0, 7) = 3;
  a(1, 4) = -1;
  C b = C::Zero();
  b(0, 5) = 1;
  b(1, 5) = 1;
  return PiecewisePolynomial<double, 2>({1.0, 3.0, 3.5}, {a, b});
}

TEST(HermiteTables, CubicCostMatrixIsTheKnownExactOne) {
  // integral_0^1 q''^2 for the cubic Hermite basis [p0, v0, p1, v1].
  Eigen::Matrix4d exact;
  exact << 12, 6, -12, 6, 6, 4, -6, 2, -12, -6, 12, -6, 6, 2, -6, 4;
  EXPECT_EQ((detail::HermiteTables<double, 2>::get().cost - exact).cwiseAbs().maxCoeff(), 0.0);
}

template <int R>
void expect_basis_reproduces_end_data() {
  const auto& tables = detail::HermiteTables<double, R>::get();
  for (int basis = 0; basis < 2 * R; ++basis) {
    const Eigen::Matrix<double, 2 * R, 1> c = tables.coefficients.col(basis);
    for (int j = 0; j < R; ++j) {
      double at0 = c[j] * double(detail::falling_factorial(j, j));
      double at1 = 0.0;
      for (int m = j; m < 2 * R; ++m)
        at1 += c[m] * double(detail::falling_factorial(m, j));
      EXPECT_NEAR(at0, basis == j ? 1.0 : 0.0, 1e-13) << "R " << R << " basis " << basis;
      EXPECT_NEAR(at1, basis == R + j ? 1.0 : 0.0, 1e-12) << "R " << R << " basis " << basis;
    }
  }
}

TEST(HermiteTables, BasisReproducesEndDerivativesForEveryOrder) {
  expect_basis_reproduces_end_data<1>();
  expect_basis_reproduces_end_data<2>();
  expect_basis_reproduces_end_data<3>();
  expect_basis_reproduces_end_data<4>();
}

template <int R>
double cost_matrix_quadrature_error(std::mt19937& rng) {
  const auto& tables = detail::HermiteTables<double, R>::get();
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<double> nodes, weights;
  gauss_legendre(8, nodes, weights);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix<double, 2 * R, 1> d;
    for (int i = 0; i < 2 * R; ++i)
      d[i] = unit(rng);
    const Eigen::Matrix<double, 2 * R, 1> c = tables.coefficients * d;
    double quadrature = 0.0;
    for (std::size_t q = 0; q < nodes.size(); ++q) {
      double value = 0.0;
      for (int m = 2 * R - 1; m >= R; --m) {
        value = value * nodes[q] + c[m] * double(detail::falling_factorial(m, R));
      }
      quadrature += weights[q] * value * value;
    }
    const double closed = d.dot(tables.cost * d);
    worst = std::max(worst, std::fabs(closed - quadrature) / std::max(1.0, quadrature));
  }
  return worst;
}

TEST(HermiteTables, CostMatrixMatchesGaussLegendreQuadrature) {
  std::mt19937 rng(7);
  EXPECT_LT(cost_matrix_quadrature_error<2>(rng), 1e-13);
  EXPECT_LT(cost_matrix_quadrature_error<3>(rng), 1e-13);
  EXPECT_LT(cost_matrix_quadrature_error<4>(rng), 1e-12);
}

TEST(PiecewisePolynomial, EvaluateAppliesTheChainRuleForEveryDerivative) {
  const auto p = known_polynomial();
  // Segment 0: T = 2, tau = (t - 1) / 2, x = 1 + 2 tau + 3 tau^7, y = -tau^4.
  const double t = 2.3;
  const double tau = (t - 1.0) / 2.0;
  const double x[5] = {1 + 2 * tau + 3 * std::pow(tau, 7), (2 + 21 * std::pow(tau, 6)) / 2,
                       126 * std::pow(tau, 5) / 4, 630 * std::pow(tau, 4) / 8,
                       2520 * std::pow(tau, 3) / 16};
  const double y[5] = {-std::pow(tau, 4), -4 * std::pow(tau, 3) / 2, -12 * tau * tau / 4,
                       -24 * tau / 8, -24.0 / 16};
  const auto s = p.sample(t);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(p.evaluate(t, k)[0], x[k], 1e-12 * std::max(1.0, std::fabs(x[k]))) << k;
    EXPECT_NEAR(p.evaluate(t, k)[1], y[k], 1e-12) << k;
    EXPECT_NEAR(s(0, k), x[k], 1e-12 * std::max(1.0, std::fabs(x[k]))) << k;
    EXPECT_NEAR(s(1, k), y[k], 1e-12) << k;
  }
  // Segment 1: T = 0.5, q = tau^5: fifth derivative 120 / T^5, sixth zero.
  EXPECT_NEAR(p.evaluate(3.2, 5)[0], 120.0 * 32.0, 1e-9);
  EXPECT_EQ(p.evaluate(3.2, 6)[0], 0.0);
  EXPECT_EQ(p.evaluate(3.2, 8)[0], 0.0);
  EXPECT_EQ(p.evaluate(3.2, -1)[0], 0.0);
}

TEST(PiecewisePolynomial, HoldsEndValuesWithZeroDerivativesOutsideTheSpan) {
  const auto p = known_polynomial();
  const auto start = p.sample(1.0);
  const auto before = p.sample(-5.0);
  EXPECT_EQ(before.col(0), start.col(0));
  EXPECT_TRUE(before.rightCols<4>().isZero(0.0));
  const auto after = p.sample(100.0);
  EXPECT_DOUBLE_EQ(after(0, 0), 1.0);  // tau^5 at tau = 1
  EXPECT_TRUE(after.rightCols<4>().isZero(0.0));
  EXPECT_EQ(p.evaluate(100.0, 0), after.col(0));
  EXPECT_TRUE(p.evaluate(100.0, 1).isZero(0.0));
  EXPECT_TRUE(p.evaluate(-100.0, 3).isZero(0.0));
  // Non-finite times give finite, documented values.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(p.sample(nan), before);
  EXPECT_EQ(p.sample(-inf), before);
  EXPECT_EQ(p.sample(inf), after);
  EXPECT_TRUE(p.evaluate(nan, 2).allFinite());
  // The last segment owns t_N; inside, the value at t_N - 0 is the held value.
  EXPECT_NEAR(p.sample(3.5 - 1e-12)(0, 0), 1.0, 1e-10);
}

TEST(PiecewisePolynomial, EmptyPolynomialEvaluatesToZero) {
  const PiecewisePolynomial<double, 3> p;
  EXPECT_TRUE(p.empty());
  EXPECT_TRUE(p.sample(1.0).isZero(0.0));
  EXPECT_TRUE(p.evaluate(1.0, 0).isZero(0.0));
  std::size_t hint = 3;
  EXPECT_TRUE(p.sample(1.0, hint).isZero(0.0));
}

TEST(PiecewisePolynomial, SegmentSearchAndHintAgreeWithDirectSampling) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> duration(0.05, 3.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<double> times{0.0};
  std::vector<PiecewisePolynomial<double, 3>::Coefficients> blocks;
  for (int i = 0; i < 200; ++i) {
    times.push_back(times.back() + duration(rng));
    PiecewisePolynomial<double, 3>::Coefficients c;
    for (int r = 0; r < 3; ++r) {
      for (int m = 0; m < 8; ++m)
        c(r, m) = unit(rng);
    }
    blocks.push_back(c);
  }
  const PiecewisePolynomial<double, 3> p(times, blocks);
  for (std::size_t i = 0; i + 1 < times.size(); ++i) {
    EXPECT_EQ(p.segment_index(times[i]), i);
    EXPECT_EQ(p.segment_index(0.5 * (times[i] + times[i + 1])), i);
  }
  EXPECT_EQ(p.segment_index(times.back()), times.size() - 2);
  std::uniform_real_distribution<double> when(-1.0, times.back() + 1.0);
  std::size_t hint = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double t = trial < 1000 ? when(rng) : -1.0 + trial * 1e-3 * times.back();
    EXPECT_EQ(p.sample(t, hint), p.sample(t)) << t;
  }
}

// The bucket search must agree with std::upper_bound also where one bucket holds many
// breakpoints (a 1000 s segment beside 0.01 s ones sends the search to its binary-search branch)
// and at every breakpoint and its neighbouring floating-point values.
TEST(PiecewisePolynomial, SegmentIndexMatchesUpperBoundForVeryUnevenBreakpoints) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> times{-3.0};
  for (int i = 0; i < 400; ++i) {
    const double u = unit(rng);
    times.push_back(times.back() + (i == 150 ? 1000.0 : u < 0.8 ? 0.01 + 0.02 * u : 5.0 * u));
  }
  const std::vector<PiecewisePolynomial<double, 1>::Coefficients> blocks(
      times.size() - 1, PiecewisePolynomial<double, 1>::Coefficients::Zero());
  const PiecewisePolynomial<double, 1> p(times, blocks);
  const auto reference = [&](double t) -> std::size_t {
    if (!(t >= times[1])) return 0;
    const auto it = std::upper_bound(times.begin() + 1, times.end() - 1, t);
    return static_cast<std::size_t>(it - (times.begin() + 1));
  };
  const double inf = std::numeric_limits<double>::infinity();
  for (const double t : times) {
    for (const double q : {std::nextafter(t, -inf), t, std::nextafter(t, inf)}) {
      ASSERT_EQ(p.segment_index(q), reference(q)) << q;
    }
  }
  std::uniform_real_distribution<double> when(times.front() - 1.0, times.back() + 1.0);
  for (int trial = 0; trial < 20000; ++trial) {
    const double t = when(rng);
    ASSERT_EQ(p.segment_index(t), reference(t)) << t;
  }
  EXPECT_EQ(p.segment_index(std::numeric_limits<double>::quiet_NaN()), 0U);
  EXPECT_EQ(p.segment_index(inf), times.size() - 2);
}

TEST(PiecewisePolynomial, SampleDoesNotAllocate) {
  const auto p = known_polynomial();
  std::size_t hint = 0;
  double sum = 0.0;
  EXPECT_EQ(test::allocations_during([&] {
              for (int i = 0; i < 100; ++i) {
                const double t = 0.5 + 0.035 * i;
                sum += p.sample(t).sum() + p.sample(t, hint).sum() + p.evaluate(t, 3).sum();
              }
            }),
            0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(PiecewisePolynomial, AssignRejectsBadBreakpointsAndCoefficients) {
  using P = PiecewisePolynomial<double, 1>;
  P p;
  P::Coefficients c = P::Coefficients::Zero();
  auto e = p.assign({0.0}, {});
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "times.size");
  e = p.assign({0.0, 1.0}, {c, c});
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "coefficients.size");
  e = p.assign({0.0, 1.0, 1.0}, {c, c});
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "times[2].time");
  EXPECT_EQ(e.value, 1.0);
  e = p.assign({0.0, std::numeric_limits<double>::quiet_NaN()}, {c});
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "times[1].time");
  P::Coefficients bad = c;
  bad(0, 3) = std::numeric_limits<double>::infinity();
  e = p.assign({0.0, 1.0, 2.0}, {c, bad});
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "coefficients[1].value");
  EXPECT_TRUE(p.empty());  // unchanged on error
  EXPECT_THROW(P({1.0, 0.0}, {c}), InvalidArgument);
}

TEST(PiecewisePolynomial, ClosedFormSquaredDerivativeMatchesQuadrature) {
  // Mixed durations 0.05 s .. 50 s, every r = 0..4.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const std::vector<double> times{0.0, 0.05, 50.05, 51.05, 51.3, 71.3};
  std::vector<PiecewisePolynomial<double, 2>::Coefficients> blocks;
  for (std::size_t i = 0; i + 1 < times.size(); ++i) {
    PiecewisePolynomial<double, 2>::Coefficients c;
    for (int r = 0; r < 2; ++r) {
      for (int m = 0; m < 8; ++m)
        c(r, m) = unit(rng);
    }
    blocks.push_back(c);
  }
  const PiecewisePolynomial<double, 2> p(times, blocks);
  std::vector<double> nodes, weights;
  gauss_legendre(8, nodes, weights);  // exact for degree 15 >= 14
  for (int r = 0; r <= 4; ++r) {
    double quadrature = 0.0;
    for (std::size_t i = 0; i + 1 < times.size(); ++i) {
      const double duration = times[i + 1] - times[i];
      for (std::size_t q = 0; q < nodes.size(); ++q) {
        const double t = times[i] + nodes[q] * duration;
        quadrature += weights[q] * duration * p.evaluate(t, r).squaredNorm();
      }
    }
    const double closed = p.squared_derivative_integral(r);
    EXPECT_NEAR(closed, quadrature, 1e-12 * quadrature) << "r " << r;
  }
  EXPECT_TRUE(std::isnan(p.squared_derivative_integral(5)));
}

TEST(PiecewiseHermite, ReproducesKnotDerivativesAndIsContinuous) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const std::vector<double> times{0.0, 0.05, 1.0, 21.0, 121.0};
  for (int order = 1; order <= 4; ++order) {
    std::vector<Eigen::Matrix<double, 3, 4>> knots(times.size());
    for (auto& k : knots) {
      for (int r = 0; r < 3; ++r) {
        for (int j = 0; j < 4; ++j)
          k(r, j) = unit(rng);
      }
    }
    PiecewisePolynomial<double, 3> p;
    ASSERT_FALSE(piecewise_hermite(times, knots, order, p));
    for (std::size_t i = 0; i + 1 < times.size(); ++i) {
      // Round-off scale of derivative k on a segment of duration T: the data enter the
      // coefficients as T^j p^(j), derivative k divides by T^k; the right end sums 8 terms
      // amplified by Hermite entries and falling factorials (~1e4).
      const double duration = times[i + 1] - times[i];
      for (int k = 0; k < order; ++k) {
        double scale = 0.0;
        for (int j = 0; j < order; ++j) {
          scale = std::max(scale, (knots[i].col(j).norm() + knots[i + 1].col(j).norm()) *
                                      std::pow(duration, j - k));
        }
        EXPECT_LT((end_derivative(p, i, 0, k) - knots[i].col(k)).norm(), 1e-14 * scale);
        EXPECT_LT((end_derivative(p, i, 1, k) - knots[i + 1].col(k)).norm(), 1e-11 * scale)
            << "order " << order << " segment " << i << " k " << k;
      }
    }
  }
  std::vector<Eigen::Matrix<double, 3, 4>> knots(2, Eigen::Matrix<double, 3, 4>::Zero());
  PiecewisePolynomial<double, 3> p;
  EXPECT_STREQ(piecewise_hermite(times, knots, 2, p).field, "derivatives.size");
  EXPECT_STREQ(piecewise_hermite(std::vector<double>{0.0, 1.0}, knots, 5, p).field, "order");
}

TEST(PiecewisePolynomial, FloatInstantiationMatchesDouble) {
  const auto pd = known_polynomial();
  std::vector<PiecewisePolynomial<float, 2>::Coefficients> blocks;
  for (std::size_t i = 0; i < pd.segment_count(); ++i) {
    blocks.push_back(pd.coefficients(i).cast<float>());
  }
  const PiecewisePolynomial<float, 2> pf({1.0F, 3.0F, 3.5F}, blocks);
  for (double t = 0.5; t < 4.0; t += 0.01) {
    // Near a breakpoint float and double may fall on different sides of it.
    if (std::fabs(t - 1.0) < 1e-3 || std::fabs(t - 3.0) < 1e-3 || std::fabs(t - 3.5) < 1e-3) {
      continue;
    }
    const auto sd = pd.sample(t);
    const auto sf = pf.sample(static_cast<float>(t));
    for (int k = 0; k < 5; ++k) {
      const double scale = std::max(1.0, sd.col(k).cwiseAbs().maxCoeff());
      EXPECT_LT((sf.col(k).cast<double>() - sd.col(k)).cwiseAbs().maxCoeff(), 2e-4 * scale)
          << t << " " << k;
    }
  }
  EXPECT_GT(pf.squared_derivative_integral(4), 0.0F);
}

}  // namespace
}  // namespace quadctl

// Tests of the motion-capture estimator on synthetic trajectories with known truth.
// clang-format off
#include "support/eigen_no_malloc.hpp"  // before any Eigen header: counts allocations under NDEBUG
// clang-format on
#include "quadctl/estimation/mocap_estimator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <array>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "quadctl/estimation.hpp"

// Counting global allocator: the no-allocation test also catches allocations outside Eigen.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// GCC cannot see that the replaced operator new above returns malloc'ed memory.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#pragma GCC diagnostic pop

namespace quadctl {
namespace {

// ---------------------------------------------------------------------------------------------
// Synthetic truth: a smooth 3-D trajectory (sums of sines), accelerations up to ~1.6 m/s^2 and
// speeds up to ~1 m/s, like the paper's tracking manoeuvres.
struct Truth {
  static constexpr int kTerms = 2;
  double amplitude[3][kTerms] = {{0.6, 0.15}, {0.5, 0.12}, {0.3, 0.08}};
  double frequency[3][kTerms] = {{0.9, 2.7}, {1.1, 3.3}, {0.7, 2.9}};
  double phase[3][kTerms] = {{0.0, 0.4}, {1.0, 0.0}, {0.3, 1.2}};
  double offset[3] = {0.0, 0.0, 1.0};

  // Derivative `order` (0..2) of the position at time t.
  Vector3d derivative(double t, int order) const {
    Vector3d out;
    for (int i = 0; i < 3; ++i) {
      double sum = order == 0 ? offset[i] : 0.0;
      for (int k = 0; k < kTerms; ++k) {
        const double w = frequency[i][k], arg = w * t + phase[i][k], a = amplitude[i][k];
        if (order == 0) sum += a * std::sin(arg);
        if (order == 1) sum += a * w * std::cos(arg);
        if (order == 2) sum -= a * w * w * std::sin(arg);
      }
      out[i] = sum;
    }
    return out;
  }
};

// How the test feeds the estimator.
struct Scenario {
  double control_period = 1e-3;  // predict() / IMU rate
  double mocap_period = 1e-2;    // 100 Hz
  double delay = 8.33e-3;        // transport delay of the mocap samples
  double noise = 1e-3;           // position noise std [m]
  bool use_input = true;         // feed the commanded acceleration (else zero)
  // Commanded-vs-true acceleration mismatch: the command leads the achieved acceleration by the
  // inner loop's lag, plus a slowly varying bias (unknown payload, drag) and white noise.
  double inner_loop_lead = 0.03;               // [s]
  Vector3d bias = Vector3d(0.2, -0.15, -0.4);  // [m/s^2]
  double command_noise = 0.05;                 // [m/s^2] per control sample
  double duration = 11.0;
  double warm_up = 1.0;  // excluded from the statistics
  unsigned seed = 1;
};

// Optional x-axis trace for the figure in docs/estimation.md: (t, p_hat_x, v_hat_x) per tick.
using Trace = std::vector<std::array<double, 3>>;
constexpr double kTraceBegin = 2.0, kTraceEnd = 4.0;

struct Metrics {
  double velocity_rms = 0;  // |v_hat - v| RMS over the 3 axes [m/s]
  double position_rms = 0;  // [m]
  double position_lag = 0;  // least-squares time shift of p_hat against p [s]
  double velocity_lag = 0;  // same for v_hat against v [s]
  std::uint32_t rejected = 0;
  std::uint32_t truncated = 0;
  std::uint32_t fused = 0;
};

// Least-squares time shift: the tau minimising sum |y_hat(t_k) - y(t_k - tau)|^2, with y the
// truth's derivative `order`. A 2 ms grid over [-30, 60] ms, then golden-section refinement.
double fit_time_shift(const Truth& truth, const std::vector<double>& times,
                      const std::vector<Vector3d>& values, int order) {
  auto cost = [&](double tau) {
    double sum = 0;
    for (std::size_t k = 0; k < times.size(); ++k) {
      sum += (values[k] - truth.derivative(times[k] - tau, order)).squaredNorm();
    }
    return sum;
  };
  double best = -0.03, best_cost = cost(best);
  for (int j = -15; j <= 30; ++j) {
    const double tau = 2e-3 * j, c = cost(tau);
    if (c < best_cost) best_cost = c, best = tau;
  }
  double lo = best - 2e-3, hi = best + 2e-3;
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 30; ++it) {  // shrinks the 4 ms bracket below 3 ns
    const double a = hi - ratio * (hi - lo), b = lo + ratio * (hi - lo);
    if (cost(a) < cost(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  return 0.5 * (lo + hi);
}

// Accumulates the error statistics of an estimate against the truth.
struct Recorder {
  std::vector<double> times;
  std::vector<Vector3d> positions, velocities;
  double sum_v = 0, sum_p = 0;
  long n = 0;

  // `keep` selects the samples of the lag fit: every 7th 1 ms tick, coprime with the 10 ms
  // measurement period, so that every phase between two measurements is represented.
  void add(const Truth& truth, double t, const Vector3d& p_hat, const Vector3d& v_hat, bool keep) {
    sum_v += (v_hat - truth.derivative(t, 1)).squaredNorm();
    sum_p += (p_hat - truth.derivative(t, 0)).squaredNorm();
    ++n;
    if (keep) {
      times.push_back(t);
      positions.push_back(p_hat);
      velocities.push_back(v_hat);
    }
  }
  Metrics metrics(const Truth& truth) const {
    Metrics out;
    out.velocity_rms = std::sqrt(sum_v / double(n));
    out.position_rms = std::sqrt(sum_p / double(n));
    out.position_lag = fit_time_shift(truth, times, positions, 0);
    out.velocity_lag = fit_time_shift(truth, times, velocities, 1);
    return out;
  }
};

// Simulation of the sensing chain: predict at the control rate with the held
// command, a delayed noisy mocap sample every mocap period.
template <typename Scalar, int kCapacity = 64>
Metrics run(const Scenario& s, MocapEstimatorParams<Scalar> params, Trace* trace = nullptr) {
  params.delay = Scalar(s.delay);
  params.position_noise_std.setConstant(Scalar(s.noise));
  MocapEstimator<Scalar, kCapacity> estimator(params);
  Truth truth;
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Recorder recorder;
  const long ticks = std::lround(s.duration / s.control_period);
  const long mocap_every = std::lround(s.mocap_period / s.control_period);
  Vector3<Scalar> command = Vector3<Scalar>::Zero();
  for (long k = 0; k <= ticks; ++k) {
    const double t = double(k) * s.control_period;
    estimator.predict(Scalar(t), command);
    if (k % mocap_every == 0 && t >= s.delay) {
      MocapMeasurement<Scalar> m;  // captured at t - delay, arriving now
      m.time = Scalar(t);
      Vector3d p = truth.derivative(t - s.delay, 0);
      for (int i = 0; i < 3; ++i)
        p[i] += s.noise * normal(rng);
      m.position = p.cast<Scalar>();
      estimator.update_position(m);
    }
    if (t >= s.warm_up) {
      const State<Scalar> x = estimator.state();
      recorder.add(truth, t, x.position.template cast<double>(), x.velocity.template cast<double>(),
                   k % 7 == 0);
      if (trace != nullptr && t >= kTraceBegin && t < kTraceEnd) {
        trace->push_back({t, double(x.position[0]), double(x.velocity[0])});
      }
    }
    // The command held over [t, t + period): what the controller asks for.
    Vector3d u = Vector3d::Zero();
    if (s.use_input) {
      u = truth.derivative(t + s.inner_loop_lead, 2) - s.bias;
      for (int i = 0; i < 3; ++i)
        u[i] += s.command_noise * normal(rng);
    }
    command = u.cast<Scalar>();
  }
  Metrics out = recorder.metrics(truth);
  out.rejected = estimator.diagnostics().rejected();
  out.truncated = estimator.diagnostics().truncated;
  out.fused = estimator.diagnostics().fused;
  return out;
}

// The feasibility study's baseline: position as measured (held), velocity a first-order
// filtered difference of the positions (time constant 20 ms), no delay compensation.
Metrics run_filtered_difference(const Scenario& s, double time_constant, Trace* trace = nullptr) {
  Truth truth;
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Recorder recorder;
  const long ticks = std::lround(s.duration / s.control_period);
  const long mocap_every = std::lround(s.mocap_period / s.control_period);
  Vector3d last = Vector3d::Zero(), velocity = Vector3d::Zero();
  bool have_last = false;
  const double alpha = s.mocap_period / (time_constant + s.mocap_period);
  for (long k = 0; k <= ticks; ++k) {
    const double t = double(k) * s.control_period;
    if (k % mocap_every == 0 && t >= s.delay) {
      Vector3d p = truth.derivative(t - s.delay, 0);
      for (int i = 0; i < 3; ++i)
        p[i] += s.noise * normal(rng);
      if (have_last) velocity += alpha * ((p - last) / s.mocap_period - velocity);
      last = p;
      have_last = true;
    }
    if (t >= s.warm_up) recorder.add(truth, t, last, velocity, k % 7 == 0);
    if (trace != nullptr && t >= kTraceBegin && t < kTraceEnd) {
      trace->push_back({t, last[0], velocity[0]});
    }
  }
  return recorder.metrics(truth);
}

void print(const char* name, const Metrics& m) {
  std::printf(
      "  %-46s velocity RMS %6.2f mm/s  position RMS %6.3f mm  lag p %6.2f ms  v %6.2f ms\n", name,
      1e3 * m.velocity_rms, 1e3 * m.position_rms, 1e3 * m.position_lag, 1e3 * m.velocity_lag);
}

void write_trace(const char* path, const Trace& with, const Trace& without, const Trace& baseline) {
  std::FILE* file = std::fopen(path, "w");
  ASSERT_NE(file, nullptr) << path;
  const Truth truth;
  std::fprintf(file,
               "t,p_true,v_true,p_compensated,v_compensated,p_naive,v_naive,p_filtered_"
               "difference,v_filtered_difference\n");
  for (std::size_t k = 0; k < with.size() && k < without.size() && k < baseline.size(); ++k) {
    const double t = with[k][0];
    std::fprintf(file, "%.4f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f\n", t,
                 truth.derivative(t, 0)[0], truth.derivative(t, 1)[0], with[k][1], with[k][2],
                 without[k][1], without[k][2], baseline[k][1], baseline[k][2]);
  }
  std::fclose(file);
  std::printf("  trace written to %s\n", path);
}

TEST(MocapEstimator, DelayCompensationCutsTheLagInHalf) {
  std::printf("1 mm noise, 100 Hz, 8.33 ms delay, predict at 1 kHz, 10 s after a 1 s warm-up\n");
  for (bool use_input : {true, false}) {
    for (unsigned seed : {1U, 2U, 3U}) {
      Scenario s;
      s.use_input = use_input;
      s.seed = seed;
      MocapEstimatorParamsd on =
          use_input ? MocapEstimatorParamsd{} : MocapEstimatorParamsd::without_input();
      MocapEstimatorParamsd off = on;
      off.compensate_delay = false;
      // QUADCTL_ESTIMATION_TRACE=<file.csv>: write the x-axis trace of the first case (the data
      // of the figure in docs/estimation.md, plotted by tests/estimation/plot_trace.py).
      const char* trace_path = std::getenv("QUADCTL_ESTIMATION_TRACE");
      const bool tracing = trace_path != nullptr && use_input && seed == 1U;
      Trace trace_with, trace_without, trace_baseline;
      const Metrics with = run<double>(s, on, tracing ? &trace_with : nullptr);
      const Metrics without = run<double>(s, off, tracing ? &trace_without : nullptr);
      if (tracing) {
        run_filtered_difference(s, 0.02, &trace_baseline);
        write_trace(trace_path, trace_with, trace_without, trace_baseline);
      }
      const char* kind = use_input ? "commanded acceleration" : "no input";
      char name[96];
      std::snprintf(name, sizeof(name), "%s, seed %u, compensated", kind, seed);
      print(name, with);
      std::snprintf(name, sizeof(name), "%s, seed %u, not compensated", kind, seed);
      print(name, without);
      EXPECT_EQ(with.rejected, 0U);
      EXPECT_EQ(without.rejected, 0U);
      EXPECT_EQ(with.truncated, 0U);
      // The lag halves (it should practically vanish for the position).
      EXPECT_LT(std::abs(with.position_lag), 0.5 * without.position_lag);
      EXPECT_LT(std::abs(with.position_lag), 1e-3);
      EXPECT_GT(without.position_lag, 0.8 * s.delay);
      if (use_input) {
        EXPECT_LT(std::abs(with.velocity_lag), 0.5 * without.velocity_lag);
      }
      EXPECT_LT(with.position_rms, 0.5 * without.position_rms);
      EXPECT_LT(with.velocity_rms, without.velocity_rms);
      if (seed == 1U) {
        const Metrics baseline = run_filtered_difference(s, 0.02);
        print("filtered difference (20 ms), not compensated", baseline);
        EXPECT_LT(with.velocity_rms, 0.5 * baseline.velocity_rms);
      }
    }
  }
}

TEST(MocapEstimator, FloatInstantiationMatchesDouble) {
  Scenario s;
  const Metrics d = run<double>(s, MocapEstimatorParamsd{});
  const Metrics f = run<float>(s, MocapEstimatorParamsf{});
  MocapEstimatorParamsf off;
  off.compensate_delay = false;
  const Metrics f_off = run<float>(s, off);
  print("double, compensated", d);
  print("float, compensated", f);
  print("float, not compensated", f_off);
  EXPECT_EQ(f.rejected, 0U);
  EXPECT_NEAR(f.velocity_rms, d.velocity_rms, 0.05 * d.velocity_rms);
  EXPECT_NEAR(f.position_rms, d.position_rms, 0.05 * d.position_rms);
  EXPECT_LT(std::abs(f.position_lag), 0.5 * f_off.position_lag);
  EXPECT_LT(std::abs(f.velocity_lag), 0.5 * f_off.velocity_lag);
}

TEST(MocapEstimator, ShortBufferTruncatesTheCompensation) {
  // 4 intervals of 1 ms cannot reach back 8.33 ms: every update after the first is fused at the
  // oldest retained time, counted, and the lag falls between the full and no compensation.
  Scenario s;
  const Metrics full = run<double>(s, MocapEstimatorParamsd{});
  const Metrics truncated = run<double, 4>(s, MocapEstimatorParamsd{});
  MocapEstimatorParamsd off;
  off.compensate_delay = false;
  const Metrics none = run<double>(s, off);
  print("buffer 64 intervals", full);
  print("buffer 4 intervals (truncated)", truncated);
  print("no compensation", none);
  EXPECT_EQ(truncated.rejected, 0U);
  EXPECT_EQ(truncated.truncated, truncated.fused - 1U);  // all but the initialising sample
  EXPECT_GT(truncated.position_lag, full.position_lag + 2e-3);
  EXPECT_LT(truncated.position_lag, none.position_lag - 2e-3);
}

// ---------------------------------------------------------------------------------------------
// Steady-state gain against an independent discrete algebraic Riccati solution.

// Structured doubling algorithm for the filter DARE
//   P = F P F' - F P h (h' P h + r)^-1 h' P F' + Q   (P the a-priori covariance),
// i.e. the control DARE with A = F', B = h. Quadratically convergent; independent of the
// estimator's own recursion.
Matrix3d solve_filter_dare(const Matrix3d& f, const Matrix3d& q, double r) {
  Matrix3d a = f.transpose();
  const Vector3d h(1.0, 0.0, 0.0);
  Matrix3d g = h * h.transpose() / r;
  Matrix3d x = q;
  for (int it = 0; it < 60; ++it) {
    const Matrix3d w = (Matrix3d::Identity() + g * x).inverse();
    const Matrix3d a_next = a * w * a;
    const Matrix3d g_next = g + a * w * g * a.transpose();
    const Matrix3d x_next = x + a.transpose() * x * w * a;
    const bool done = (x_next - x).norm() <= 1e-15 * x_next.norm();
    a = a_next;
    g = g_next;
    x = x_next;
    if (done) break;
  }
  return x;
}

TEST(MocapEstimator, SteadyStateGainMatchesDiscreteRiccati) {
  MocapEstimatorParamsd params;
  params.position_noise_std = Vector3d(1e-3, 1e-3, 2e-3);  // one axis different
  MocapEstimatord estimator(params);
  const double period = 0.01;
  for (int k = 0; k <= 30000; ++k) {  // 30 s: predict at 1 kHz, measurements at 100 Hz
    const double t = 1e-3 * k;
    estimator.predict(t, Vector3d::Zero());
    if (k % 10 == 0 && k > 0) {
      MocapMeasurement<double> m;
      m.time = t;
      m.position = Vector3d(0.1, -0.2, 1.0);
      ASSERT_TRUE(estimator.update_position(m).accepted());
    }
  }
  const Matrix3d f = MocapEstimatord::transition(period);
  std::printf("steady-state gain (p, v, d) and closed-loop poles at T = %.3f s\n", period);
  for (int axis = 0; axis < 3; ++axis) {
    const double qa = std::pow(params.acceleration_noise_density[axis], 2);
    const double qd = std::pow(params.disturbance_noise_density[axis], 2);
    const double r = std::pow(params.position_noise_std[axis], 2);
    const Matrix3d q = MocapEstimatord::process_noise(period, qa, qd);
    const Matrix3d prior = solve_filter_dare(f, q, r);
    // The DARE residual is round-off: the solution is a fixed point of the Riccati map.
    const Vector3d ph = prior.col(0);
    const Matrix3d residual =
        f * (prior - ph * ph.transpose() / (ph[0] + r)) * f.transpose() + q - prior;
    EXPECT_LT(residual.norm(), 1e-12 * prior.norm());
    const Vector3d expected = ph / (ph[0] + r);
    const Vector3d gain = estimator.diagnostics().gain.col(axis);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(gain[i], expected[i], 1e-9 * std::abs(expected[i]));
    Matrix3d closed = (Matrix3d::Identity() - expected * Vector3d(1, 0, 0).transpose()) * f;
    const Eigen::Vector3cd z = closed.eigenvalues();
    std::printf("  axis %d: K = (%.5f, %.4f, %.3f); continuous poles", axis, expected[0],
                expected[1], expected[2]);
    for (int i = 0; i < 3; ++i) {
      const std::complex<double> s_pole = std::log(z[i]) / period;
      std::printf("  %.2f%+.2fi", s_pole.real(), s_pole.imag());
    }
    std::printf("  (|s| %.1f, %.1f, %.1f rad/s; 2-state estimate %.1f rad/s)\n",
                std::abs(std::log(z[0]) / period), std::abs(std::log(z[1]) / period),
                std::abs(std::log(z[2]) / period), mocap_filter_bandwidth(params, period)[axis]);
    for (int i = 0; i < 3; ++i)
      EXPECT_LT(std::abs(z[i]), 1.0);  // the filter is stable
  }
}

// ---------------------------------------------------------------------------------------------
// Bad measurements.

// Runs two estimators on the same data; `bad` additionally receives the hostile samples.
class BadMeasurementTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int k = 0; k < 1005; ++k)
      advance(true);  // 1 s to converge, then 4 ms past a sample
  }
  // One 1 ms tick with the commanded acceleration of the truth; a mocap sample every 10 ms.
  void advance(bool with_mocap = true) {
    const double t = 1e-3 * double(tick_);
    reference_.predict(t, command_);
    bad_.predict(t, command_);
    if (with_mocap && tick_ % 10 == 0 && tick_ > 0) {
      const MocapMeasurement<double> m = good_sample(t);
      EXPECT_TRUE(reference_.update_position(m).accepted());
      EXPECT_TRUE(bad_.update_position(m).accepted());
    }
    command_ = truth_.derivative(t, 2);
    ++tick_;
  }
  MocapMeasurement<double> good_sample(double arrival) {
    MocapMeasurement<double> m;
    m.time = arrival;
    m.position = truth_.derivative(arrival - reference_.params().delay, 0);
    for (int i = 0; i < 3; ++i)
      m.position[i] += 1e-3 * normal_(rng_);
    return m;
  }
  double now() const { return reference_.time(); }
  void expect_identical() {
    const State<double> a = reference_.state(), b = bad_.state();
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(a.position[i], b.position[i]);
      EXPECT_EQ(a.velocity[i], b.velocity[i]);
    }
  }

  Truth truth_;
  MocapEstimatord reference_, bad_;
  Vector3d command_ = Vector3d::Zero();
  long tick_ = 0;
  std::mt19937 rng_{7};
  std::normal_distribution<double> normal_{0.0, 1.0};
};

TEST_F(BadMeasurementTest, NonFiniteIsRejectedAndCounted) {
  MocapMeasurement<double> m = good_sample(now() - 5e-4);
  m.position[1] = std::numeric_limits<double>::quiet_NaN();
  MeasurementResult result = bad_.update_position(m);
  EXPECT_EQ(result.outcome, MeasurementOutcome::kRejectedNonFinite);
  EXPECT_TRUE(result.report.has(StatusFlag::kMeasurementRejected));
  EXPECT_TRUE(result.report.has(StatusFlag::kNonFiniteInput));
  EXPECT_EQ(result.report.status, StepStatus::kInvalidInput);
  m = good_sample(now() - 4e-4);
  m.has_euler = true;
  m.euler = Vector3d(0.0, std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_EQ(bad_.update_position(m).outcome, MeasurementOutcome::kRejectedNonFinite);
  EXPECT_EQ(bad_.diagnostics().rejected_non_finite, 2U);
  expect_identical();
  for (int k = 0; k < 100; ++k)
    advance();
  expect_identical();
  EXPECT_TRUE(bad_.state().all_finite());
}

TEST_F(BadMeasurementTest, OneMetreJumpIsGatedAndCounted) {
  // Arrives between two regular samples (its own valid stamp), 1 m off.
  MocapMeasurement<double> m = good_sample(now() - 5e-4);
  m.position[0] += 1.0;
  m.has_euler = true;  // its orientation is not used either
  m.euler = Vector3d(0.1, 0.2, 0.3);
  const MeasurementResult result = bad_.update_position(m);
  EXPECT_EQ(result.outcome, MeasurementOutcome::kRejectedGate);
  EXPECT_TRUE(result.report.has(StatusFlag::kMeasurementRejected));
  EXPECT_EQ(result.report.status, StepStatus::kLimited);
  EXPECT_EQ(bad_.diagnostics().mocap_euler, Vector3d::Zero());
  EXPECT_EQ(bad_.diagnostics().attitude_source, AttitudeSource::kNone);
  EXPECT_EQ(bad_.diagnostics().rejected_gate, 1U);
  EXPECT_NEAR(bad_.diagnostics().innovation[0], 1.0, 0.01);
  expect_identical();
  for (int k = 0; k < 100; ++k)
    advance();
  expect_identical();
}

TEST_F(BadMeasurementTest, RepeatedOlderAndFutureStampsAreRejected) {
  const double last = 1e-3 * double(((tick_ - 1) / 10) * 10);  // stamp of the last sample
  MocapMeasurement<double> m = good_sample(last);
  m.position[2] += 0.01;  // a different value under a repeated stamp
  EXPECT_EQ(bad_.update_position(m).outcome, MeasurementOutcome::kRejectedStamp);
  m = good_sample(last - 0.02);
  EXPECT_EQ(bad_.update_position(m).outcome, MeasurementOutcome::kRejectedStamp);
  m = good_sample(now() + 0.01);  // from the future of the estimator's clock
  EXPECT_EQ(bad_.update_position(m).outcome, MeasurementOutcome::kRejectedStamp);
  m = good_sample(now());
  m.time = std::numeric_limits<double>::quiet_NaN();
  const MeasurementResult result = bad_.update_position(m);
  EXPECT_EQ(result.outcome, MeasurementOutcome::kRejectedStamp);
  EXPECT_TRUE(result.report.has(StatusFlag::kInvalidTimeStep));
  EXPECT_EQ(bad_.diagnostics().rejected_stamp, 4U);
  EXPECT_EQ(bad_.diagnostics().rejected(), 4U);
  expect_identical();
  for (int k = 0; k < 100; ++k)
    advance();
  expect_identical();
}

TEST_F(BadMeasurementTest, OutlierInsideTheGateMovesTheEstimateLessThanTheGate) {
  const double gate = bad_.params().gate_min_distance;
  MocapMeasurement<double> m = good_sample(now() - 5e-4);
  m.position[0] += 0.8 * gate;
  const MeasurementResult result = bad_.update_position(m);
  ASSERT_EQ(result.outcome, MeasurementOutcome::kFused);
  const double shift = bad_.state().position[0] - reference_.state().position[0];
  // The correction K nu at the capture time, carried linearly to now over tau:
  // shift = (K_p + K_v tau + K_d tau^2 / 2) nu, and it stays well inside the gate.
  const double tau = now() - bad_.diagnostics().delayed_time;
  const Vector3d gain = bad_.diagnostics().gain.col(0);
  const double nu = bad_.diagnostics().innovation[0];
  EXPECT_NEAR(tau, bad_.params().delay + 5e-4, 1e-12);
  EXPECT_NEAR(shift, (gain[0] + gain[1] * tau + 0.5 * gain[2] * tau * tau) * nu, 1e-12);
  EXPECT_GT(std::abs(shift), 0.1 * gate);
  EXPECT_LT(std::abs(shift), 0.5 * gate);
  for (int k = 0; k < 1000; ++k)
    advance();
  EXPECT_LT((bad_.state().position - reference_.state().position).norm(), 1e-4);
}

TEST_F(BadMeasurementTest, PersistentJumpResetsAfterTheConfiguredCount) {
  const int limit = bad_.params().reset_after_rejections;
  for (int n = 1; n <= limit; ++n) {
    for (int k = 0; k < 10; ++k)
      advance(false);
    MocapMeasurement<double> m = good_sample(now());
    m.position[1] += 1.0;  // the vehicle really is 1 m away now (e.g. a re-acquired track)
    const MeasurementOutcome outcome = bad_.update_position(m).outcome;
    EXPECT_EQ(outcome, n < limit ? MeasurementOutcome::kRejectedGate : MeasurementOutcome::kReset);
  }
  EXPECT_EQ(bad_.diagnostics().rejected_gate, std::uint32_t(limit - 1));
  EXPECT_EQ(bad_.diagnostics().resets, 1U);
  const Vector3d expected = truth_.derivative(now(), 0) + Vector3d(0.0, 1.0, 0.0);
  EXPECT_LT((bad_.state().position - expected).norm(), 0.01);
}

TEST_F(BadMeasurementTest, DropoutOpensTheGateAndRecovers) {
  for (int k = 0; k < 1000; ++k)
    advance(false);  // 1 s without motion capture
  EXPECT_GT(bad_.diagnostics().position_std[0], 10.0 * reference_.params().position_noise_std[0]);
  for (int k = 0; k < 500; ++k)
    advance(true);
  EXPECT_EQ(bad_.diagnostics().rejected(), 0U);
  EXPECT_LT((bad_.state().position - truth_.derivative(now(), 0)).norm(), 3e-3);
  EXPECT_LT((bad_.state().velocity - truth_.derivative(now(), 1)).norm(), 0.05);
}

// ---------------------------------------------------------------------------------------------
// Prediction input checks, the IMU channel, parameters, allocation.

TEST(MocapEstimator, PredictRejectsBadTimeAndReplacesBadInput) {
  MocapEstimatord a, b;
  for (MocapEstimatord* e : {&a, &b}) {
    e->predict(0.0, Vector3d::Zero());
    MocapMeasurement<double> m;
    m.time = 0.0;
    m.position = Vector3d(1, 2, 3);
    EXPECT_EQ(e->update_position(m).outcome, MeasurementOutcome::kInitialised);
  }
  EXPECT_EQ(a.predict(0.0, Vector3d::Zero()).status, StepStatus::kInvalidInput);
  EXPECT_TRUE(a.predict(-1.0, Vector3d::Zero()).has(StatusFlag::kInvalidTimeStep));
  EXPECT_TRUE(a.predict(std::numeric_limits<double>::infinity(), Vector3d::Zero())
                  .has(StatusFlag::kInvalidTimeStep));
  EXPECT_EQ(a.time(), 0.0);
  const StepReport r = a.predict(0.01, Vector3d(std::nan(""), 0, 0));
  EXPECT_TRUE(r.has(StatusFlag::kNonFiniteInput));
  b.predict(0.01, Vector3d::Zero());
  EXPECT_EQ(a.diagnostics().invalid_predictions, 4U);
  EXPECT_TRUE(a.state().all_finite());
  EXPECT_EQ(a.state().position, b.state().position);
  EXPECT_EQ(a.state().velocity, b.state().velocity);
  EXPECT_DOUBLE_EQ(a.time(), 0.01);
}

TEST(MocapEstimator, ResetBehavesLikeANewEstimator) {
  MocapEstimatord used, fresh;
  auto feed = [](MocapEstimatord& e, double t0) {
    for (int k = 0; k <= 200; ++k) {
      const double t = t0 + 1e-3 * k;
      e.predict(t, Vector3d(0.1, 0.0, -0.2));
      if (k % 10 == 0) {
        MocapMeasurement<double> m;
        m.time = t;
        m.position = Vector3d(0.5 * t, 0.0, 1.0);
        e.update_position(m);
      }
    }
  };
  feed(used, 0.0);
  MocapMeasurement<double> nan_sample;
  nan_sample.time = 5.0;
  nan_sample.position[0] = std::nan("");
  used.update_position(nan_sample);
  used.reset();
  EXPECT_FALSE(used.initialised());
  EXPECT_EQ(used.diagnostics().rejected(), 0U);
  feed(used, 3.0);
  feed(fresh, 3.0);
  EXPECT_EQ(used.state().position, fresh.state().position);
  EXPECT_EQ(used.state().velocity, fresh.state().velocity);
  EXPECT_EQ(used.diagnostics().fused, fresh.diagnostics().fused);
}

TEST(MocapEstimator, ImuGivesAttitudeAndEulerRatesThroughEq4) {
  MocapEstimatorParamsd params;
  params.imu_delay = 2e-3;
  MocapEstimatord e(params);
  e.predict(0.0, Vector3d::Zero());
  // Before any IMU sample the mocap orientation is the attitude (rates zero).
  MocapMeasurement<double> m;
  m.time = 0.0;
  m.has_euler = true;
  m.euler = Vector3d(0.01, 0.02, 0.5);
  e.update_position(m);
  EXPECT_EQ(e.diagnostics().attitude_source, AttitudeSource::kMocap);
  EXPECT_EQ(e.state().euler, m.euler);
  EXPECT_EQ(e.state().euler_rate, Vector3d::Zero());

  const Vector3d euler(0.3, -0.2, 1.0), euler_rate(0.5, -0.4, 0.8);
  ImuMeasurement<double> imu;
  imu.time = 0.001;
  imu.euler = euler;
  imu.body_rate = euler_rate_matrix(euler) * euler_rate;  // Omega_B = T Theta_dot, eq (4)
  e.predict(0.001, Vector3d::Zero());
  EXPECT_TRUE(e.update_imu(imu).ok());
  EXPECT_EQ(e.diagnostics().attitude_source, AttitudeSource::kImu);
  const State<double> x = e.state();
  EXPECT_LT((x.euler_rate - euler_rate).norm(), 1e-12);
  // Extrapolated over the IMU delay (capture 2 ms before arrival = now).
  EXPECT_LT((x.euler - (euler + 2e-3 * euler_rate)).norm(), 1e-12);
  // ... and at most max_imu_extrapolation.
  e.predict(1.0, Vector3d::Zero());
  EXPECT_LT((e.state().euler - (euler + params.max_imu_extrapolation * euler_rate)).norm(), 1e-12);

  // Bad samples are rejected and the previous attitude kept.
  ImuMeasurement<double> bad = imu;
  bad.time = 0.5;
  bad.body_rate[2] = std::nan("");
  EXPECT_TRUE(e.update_imu(bad).has(StatusFlag::kMeasurementRejected));
  bad = imu;  // repeated stamp
  EXPECT_TRUE(e.update_imu(bad).has(StatusFlag::kInvalidTimeStep));
  EXPECT_EQ(e.diagnostics().imu_rejected, 2U);
  EXPECT_LT((e.state().euler_rate - euler_rate).norm(), 1e-12);

  // At the eq (4) singularity (cos(phi) = 0) the rate is clamped, flagged and finite.
  ImuMeasurement<double> singular;
  singular.time = 0.6;
  singular.euler = Vector3d(0.5 * 3.14159265358979323846, 0.0, 0.0);
  singular.body_rate = Vector3d(0.1, 0.1, 0.1);
  EXPECT_TRUE(e.update_imu(singular).has(StatusFlag::kEulerSingularity));
  EXPECT_TRUE(e.state().all_finite());
  EXPECT_EQ(e.diagnostics().euler_singular, 1U);
}

TEST(MocapEstimator, ParametersAreValidatedWithTheFieldNamed) {
  MocapEstimatorParamsd params;
  EXPECT_TRUE(params.check().ok());
  params.position_noise_std[1] = -1.0;
  const ValidationError e = params.check();
  EXPECT_STREQ(e.field, "position_noise_std.y");
  EXPECT_EQ(e.value, -1.0);
  params = MocapEstimatorParamsd{};
  params.delay = std::nan("");
  EXPECT_STREQ(params.check().field, "delay");
  params = MocapEstimatorParamsd{};
  params.reset_after_rejections = 0;
  EXPECT_STREQ(params.check().field, "reset_after_rejections");
  params = MocapEstimatorParamsd{};
  params.gate_sigma = 0.0;
  try {
    MocapEstimatord estimator(params);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("gate_sigma"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("got 0"), std::string::npos);
  }
}

template <typename Scalar>
void run_without_allocation() {
  MocapEstimator<Scalar> estimator;
  Truth truth;
  // Noise drawn before the checked region.
  std::mt19937 rng(3);
  std::normal_distribution<double> normal(0.0, 1e-3);
  std::vector<Vector3d> noise(200);
  for (Vector3d& n : noise)
    n = Vector3d(normal(rng), normal(rng), normal(rng));
  Eigen::Matrix<Scalar, 3, 1> checksum = Eigen::Matrix<Scalar, 3, 1>::Zero();
  const long before = g_allocations.load();
  const int eigen_allocations = quadctl_test::eigen_allocations_during([&] {
    for (int k = 0; k < 2000; ++k) {
      const double t = 1e-3 * k;
      estimator.predict(Scalar(t), truth.derivative(t, 2).cast<Scalar>());
      ImuMeasurement<Scalar> imu;
      imu.time = Scalar(t);
      imu.euler = Vector3<Scalar>(Scalar(0.01), Scalar(0.02), Scalar(0.03));
      imu.body_rate = Vector3<Scalar>(Scalar(0.1), Scalar(0.0), Scalar(0.0));
      estimator.update_imu(imu);
      if (k % 10 == 0) {
        MocapMeasurement<Scalar> m;
        m.time = Scalar(t);
        m.position = (truth.derivative(t - 8.33e-3, 0) + noise[std::size_t(k / 10)]).cast<Scalar>();
        if (k == 500) m.position[0] = Scalar(std::nan(""));
        if (k == 700) m.position[0] += Scalar(1);
        estimator.update_position(m);
      }
      checksum += estimator.state().velocity;
    }
  });
  EXPECT_EQ(eigen_allocations, 0);
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_TRUE(checksum.allFinite());
  EXPECT_EQ(estimator.diagnostics().rejected(), 2U);
}

TEST(MocapEstimator, StepsDoNotAllocateDouble) {
  run_without_allocation<double>();
}
TEST(MocapEstimator, StepsDoNotAllocateFloat) {
  run_without_allocation<float>();
}

}  // namespace
}  // namespace quadctl

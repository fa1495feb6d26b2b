// Private: RAII owners for the SUNDIALS objects the simulator uses, and typed views onto N_Vector
// data. Only src/sim/ includes this file; no public header sees SUNDIALS.
#pragma once

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nonlinearsolver.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <Eigen/Core>
#include <memory>
#include <type_traits>

namespace quadctl::sim::detail {

static_assert(std::is_same_v<sunrealtype, double>, "quadctl::sim expects double sunrealtype");

/// SUNContext owner (SUNContext is a pointer to an opaque struct).
struct ContextDeleter {
  void operator()(std::remove_pointer_t<SUNContext>* ctx) const noexcept {
    SUNContext c = ctx;
    SUNContext_Free(&c);
  }
};
using ContextHandle = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;

struct VectorDeleter {
  void operator()(std::remove_pointer_t<N_Vector>* v) const noexcept { N_VDestroy(v); }
};
using VectorHandle = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;

struct CvodeDeleter {
  void operator()(void* mem) const noexcept { CVodeFree(&mem); }
};
using CvodeHandle = std::unique_ptr<void, CvodeDeleter>;

struct NonlinearSolverDeleter {
  void operator()(std::remove_pointer_t<SUNNonlinearSolver>* s) const noexcept {
    SUNNonlinSolFree(s);
  }
};
using NonlinearSolverHandle =
    std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverDeleter>;

struct MatrixDeleter {
  void operator()(std::remove_pointer_t<SUNMatrix>* m) const noexcept { SUNMatDestroy(m); }
};
using MatrixHandle = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;

struct LinearSolverDeleter {
  void operator()(std::remove_pointer_t<SUNLinearSolver>* s) const noexcept { SUNLinSolFree(s); }
};
using LinearSolverHandle =
    std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;

/// Typed view onto the contiguous data of a serial N_Vector.
class VectorView {
 public:
  explicit VectorView(N_Vector v) noexcept
      : data_(N_VGetArrayPointer(v)), size_(static_cast<long>(N_VGetLength(v))) {}
  VectorView(double* data, long size) noexcept : data_(data), size_(size) {}

  Eigen::Map<Eigen::Vector3d> vec3(long offset) const noexcept {
    return Eigen::Map<Eigen::Vector3d>(data_ + offset);
  }
  Eigen::Map<Eigen::Vector4d> vec4(long offset) const noexcept {
    return Eigen::Map<Eigen::Vector4d>(data_ + offset);
  }
  Eigen::Map<Eigen::VectorXd> all() const noexcept {
    return Eigen::Map<Eigen::VectorXd>(data_, size_);
  }
  double* data() const noexcept { return data_; }
  long size() const noexcept { return size_; }

 private:
  double* data_;
  long size_;
};

}  // namespace quadctl::sim::detail

// CVODE (Adams, BDF) and ARKODE ERKStep backends (solver_backends.hpp), SUNDIALS 6.4 API.
//
// Every SUNDIALS object is owned by a unique_ptr whose deleter is the library's destructor, so
// an exception between creation and the end of the solve leaks nothing. The right-hand side is
// called from C: an exception it throws (or a non-finite result) is stored, reported to
// SUNDIALS as a failure (-1) and re-thrown once the solver call has returned. The failure is
// sticky: SUNDIALS treats some failures as recoverable (the fixed-point iteration of
// cvode-adams turns them into a convergence failure and retries with a smaller step), and if
// the retry succeeded the solver would creep towards the bad point step by step; when every
// later call fails too, it gives up after a few step reductions.
#include "integrators/reference/solver_backends.hpp"
#include "integrators/reference/solvers.hpp"

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace cwm::reference::detail {
namespace {

struct RhsData {
  const ContinuousModel* model;
  Index batch;
  std::exception_ptr error;  // what the right-hand side threw
  std::string message;       // SUNDIALS's own text for its last error
};

// SUNDIALS reports errors through this handler instead of printing them; the text ("At t = ...,
// mxstep steps taken before reaching tout") goes into the exception.
void sundials_error(int error_code, const char* /*module*/, const char* /*function*/, char* msg, void* data) {
  if (error_code < 0 && msg) static_cast<RhsData*>(data)->message = msg;
}

int sundials_rhs(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* d = static_cast<RhsData*>(user_data);
  if (d->error) return -1;
  try {
    d->model->rhs(N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), d->batch);
    check_rhs_finite(N_VGetArrayPointer(ydot), Index(N_VGetLength_Serial(ydot)), t);
    return 0;
  } catch (...) {
    d->error = std::current_exception();
    return -1;
  }
}

struct ContextDeleter {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct LinSolDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct NonlinSolDeleter {
  void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* m) const { CVodeFree(&m); }
};
struct ErkDeleter {
  void operator()(void* m) const { ERKStepFree(&m); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinSolPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinSolDeleter>;
using NonlinSolPtr = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinSolDeleter>;

// Turns a negative SUNDIALS return flag into a runtime_error naming the solver, the call, the
// flag and SUNDIALS's message; `flag_name` is the package's XxxGetReturnFlagName (its result is
// malloc'ed).
void check_flag(int flag, const char* solver, const char* call, char* (*flag_name)(long int),
                const std::string& message = {}) {
  if (flag >= 0) return;
  std::string name = std::to_string(flag);
  if (flag_name) {
    char* n = flag_name(flag);
    if (n) {
      name = n;
      std::free(n);
    }
  }
  throw std::runtime_error(std::string(solver) + ": " + call + " failed with " + name +
                           (message.empty() ? std::string() : " (" + message + ")"));
}

template <class P>
P check_created(P p, const char* solver, const char* what) {
  if (!p) throw std::runtime_error(std::string(solver) + ": could not create " + what);
  return p;
}

ContextPtr make_context(const char* solver) {
  SUNContext ctx = nullptr;
  check_flag(SUNContext_Create(nullptr, &ctx), solver, "SUNContext_Create", nullptr);
  return ContextPtr(ctx);
}

VectorPtr make_vector(const Vec<double>& y0, SUNContext ctx, const char* solver) {
  VectorPtr y(check_created(N_VNew_Serial(sunindextype(y0.size()), ctx), solver, "an N_Vector"));
  std::copy(y0.data(), y0.data() + y0.size(), N_VGetArrayPointer(y.get()));
  return y;
}

Vec<double> copy_out(N_Vector y) {
  return Eigen::Map<const Vec<double>>(N_VGetArrayPointer(y), Index(N_VGetLength_Serial(y)));
}

// Re-throws a stored right-hand-side failure: InputError as it is (the input was wrong), any
// other exception as a runtime_error naming the solver.
void rethrow_rhs_error(const RhsData& d, const char* solver) {
  if (!d.error) return;
  try {
    std::rethrow_exception(d.error);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string(solver) + ": " + e.what());
  }
}

}  // namespace

BackendRun run_cvode(const BackendInput& in, CvodeMethod method) {
  const char* solver = method == CvodeMethod::adams ? "cvode-adams" : "cvode-bdf";
  RhsData data{&in.model, in.batch, nullptr, {}};
  const auto check = [&](int flag, const char* call) {
    check_flag(flag, solver, call, CVodeGetReturnFlagName, data.message);
  };

  ContextPtr ctx = make_context(solver);
  VectorPtr y = make_vector(in.y0, ctx.get(), solver);
  MatrixPtr A;
  LinSolPtr LS;
  NonlinSolPtr NLS;
  std::unique_ptr<void, CvodeDeleter> mem(
      check_created(CVodeCreate(method == CvodeMethod::adams ? CV_ADAMS : CV_BDF, ctx.get()), solver, "CVODE"));
  check(CVodeSetErrHandlerFn(mem.get(), sundials_error, &data), "CVodeSetErrHandlerFn");
  check(CVodeInit(mem.get(), sundials_rhs, 0.0, y.get()), "CVodeInit");
  check(CVodeSStolerances(mem.get(), in.rtol, in.atol), "CVodeSStolerances");
  check(CVodeSetUserData(mem.get(), &data), "CVodeSetUserData");
  check(CVodeSetMaxNumSteps(mem.get(), kMaxSolverSteps), "CVodeSetMaxNumSteps");
  if (method == CvodeMethod::adams) {
    // Adams is for non-stiff problems: functional (fixed-point) iteration needs no Jacobian.
    NLS.reset(check_created(SUNNonlinSol_FixedPoint(y.get(), 0, ctx.get()), solver, "the fixed-point solver"));
    check(CVodeSetNonlinearSolver(mem.get(), NLS.get()), "CVodeSetNonlinearSolver");
  } else {
    // BDF: CVODE's default Newton iteration on a dense matrix; no Jacobian function is set, so
    // CVODE builds it by difference quotients.
    const auto n = sunindextype(in.y0.size());
    A.reset(check_created(SUNDenseMatrix(n, n, ctx.get()), solver, "the dense matrix"));
    LS.reset(check_created(SUNLinSol_Dense(y.get(), A.get(), ctx.get()), solver, "the dense linear solver"));
    check(CVodeSetLinearSolver(mem.get(), LS.get(), A.get()), "CVodeSetLinearSolver");
  }

  BackendRun run;
  realtype t = 0.0;
  for (const double tout : in.targets) {
    check(CVodeSetStopTime(mem.get(), tout), "CVodeSetStopTime");
    const int flag = CVode(mem.get(), tout, y.get(), &t, CV_NORMAL);
    rethrow_rhs_error(data, solver);
    check(flag, "CVode");
    run.states.push_back(copy_out(y.get()));
  }
  long steps = 0, evals = 0, jac_evals = 0;
  check(CVodeGetNumSteps(mem.get(), &steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(mem.get(), &evals), "CVodeGetNumRhsEvals");
  if (method == CvodeMethod::bdf) check(CVodeGetNumLinRhsEvals(mem.get(), &jac_evals), "CVodeGetNumLinRhsEvals");
  run.steps = steps;
  run.rhs_evals = evals + jac_evals;
  return run;
}

BackendRun run_arkode_erk(const BackendInput& in) {
  const char* solver = "arkode-erk";
  RhsData data{&in.model, in.batch, nullptr, {}};
  const auto check = [&](int flag, const char* call) {
    check_flag(flag, solver, call, ERKStepGetReturnFlagName, data.message);
  };

  ContextPtr ctx = make_context(solver);
  VectorPtr y = make_vector(in.y0, ctx.get(), solver);
  std::unique_ptr<void, ErkDeleter> mem(
      check_created(ERKStepCreate(sundials_rhs, 0.0, y.get(), ctx.get()), solver, "ERKStep"));
  check(ERKStepSetErrHandlerFn(mem.get(), sundials_error, &data), "ERKStepSetErrHandlerFn");
  check(ERKStepSStolerances(mem.get(), in.rtol, in.atol), "ERKStepSStolerances");
  check(ERKStepSetTableNum(mem.get(), ARKODE_FEHLBERG_13_7_8), "ERKStepSetTableNum");
  check(ERKStepSetUserData(mem.get(), &data), "ERKStepSetUserData");
  check(ERKStepSetMaxNumSteps(mem.get(), kMaxSolverSteps), "ERKStepSetMaxNumSteps");

  BackendRun run;
  realtype t = 0.0;
  for (const double tout : in.targets) {
    check(ERKStepSetStopTime(mem.get(), tout), "ERKStepSetStopTime");
    const int flag = ERKStepEvolve(mem.get(), tout, y.get(), &t, ARK_NORMAL);
    rethrow_rhs_error(data, solver);
    check(flag, "ERKStepEvolve");
    run.states.push_back(copy_out(y.get()));
  }
  long steps = 0, evals = 0;
  check(ERKStepGetNumSteps(mem.get(), &steps), "ERKStepGetNumSteps");
  check(ERKStepGetNumRhsEvals(mem.get(), &evals), "ERKStepGetNumRhsEvals");
  run.steps = steps;
  run.rhs_evals = evals;
  return run;
}

}  // namespace cwm::reference::detail

// Study `laplacian`: bias and variance of the Hutchinson finite-difference Laplace-Beltrami
// estimator of the screened-Poisson loss (REFERENCE.md 6, lib/losses/laplacian.hpp) against the
// number of probes n and the step eps, on functions whose hyperbolic Laplacian is known exactly.
//
// On the ball, g = lambda^2 delta with lambda = 2 / (1 - |z|^2), and for a conformal metric
//   Delta_G f = lambda^-2 (Delta_E f + (D - 2) lambda z . grad f),
// so a closed-form Euclidean Laplacian and gradient give the exact value. Test functions:
//   cosh_distance  f = (1 + |z|^2) / (1 - |z|^2) = cosh d(0, z):  Delta_G f = D f (an eigenfunction)
//   exp_linear     f = exp(c . z):  Delta_E f = |c|^2 f, grad f = c f   (full-rank Hessian c c^T f)
//   quadratic      f = |z|^2:       Delta_E f = 2D, grad f = 2z        (diagonal Hessian: no probe variance)
// The error of one estimate splits exactly into two parts, measured separately with the same probes:
//   fd error     estimate - hutch(r), hutch(r) = lambda^-2 ((1/n) sum_k r_k^T H r_k + (D-2) lambda z.grad f)
//                with the exact Hessian H: finite-difference truncation (~eps^2) and rounding (~u/eps^2)
//   probe error  hutch(r) - exact: the Hutchinson trace noise, zero mean, variance ~ 1/n
// Both are RMS over points and probe replicas, relative to the RMS of the exact values.
#include <cmath>
#include <numbers>

#include "common/csv.hpp"
#include "common/figure.hpp"
#include "common/fit.hpp"
#include "common/output_dir.hpp"
#include "common/distributed_for.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/study_cli.hpp"
#include "common/summary.hpp"
#include "random/noise.hpp"
#include "losses/laplacian.hpp"

namespace {

using namespace cwm;
using namespace cwm::study;

struct TestFunction {
  std::string name;
  std::function<double(const RowVec<double>&)> f;
  std::function<double(const RowVec<double>&)> laplacian;  // exact Delta_G f
  std::function<Mat<double>(const RowVec<double>&)> hessian;  // exact Euclidean Hessian
  std::function<RowVec<double>(const RowVec<double>&)> gradient;
};

RowVec<double> direction_c(Index D) {
  RowVec<double> c(D);
  for (Index i = 0; i < D; ++i) c(i) = 1.0 / double(i + 1);
  return c * (1.5 / c.norm());  // |c| = 1.5
}

std::vector<TestFunction> test_functions(Index D) {
  const RowVec<double> c = direction_c(D);
  const double d = double(D);
  auto lam = [](const RowVec<double>& z) { return 2.0 / (1.0 - z.squaredNorm()); };
  return {
      {"cosh_distance", [](const RowVec<double>& z) { return (1 + z.squaredNorm()) / (1 - z.squaredNorm()); },
       [d](const RowVec<double>& z) { return d * (1 + z.squaredNorm()) / (1 - z.squaredNorm()); },
       [D](const RowVec<double>& z) {  // f = (1+s)/(1-s): grad = 4z/(1-s)^2, H = 4I/(1-s)^2 + 16 z z^T/(1-s)^3
         const double o = 1 - z.squaredNorm();
         return Mat<double>(4.0 / (o * o) * Mat<double>::Identity(D, D) + 16.0 / (o * o * o) * z.transpose() * z);
       },
       [](const RowVec<double>& z) {
         const double o = 1 - z.squaredNorm();
         return RowVec<double>(4.0 / (o * o) * z);
       }},
      {"exp_linear", [c](const RowVec<double>& z) { return std::exp(c.dot(z)); },
       [c, d, lam](const RowVec<double>& z) {
         const double f = std::exp(c.dot(z)), l = lam(z);
         return (c.squaredNorm() * f + (d - 2) * l * c.dot(z) * f) / (l * l);
       },
       [c](const RowVec<double>& z) { return Mat<double>(std::exp(c.dot(z)) * c.transpose() * c); },
       [c](const RowVec<double>& z) { return RowVec<double>(std::exp(c.dot(z)) * c); }},
      {"quadratic", [](const RowVec<double>& z) { return z.squaredNorm(); },
       [d, lam](const RowVec<double>& z) {
         const double l = lam(z);
         return (2 * d + (d - 2) * l * 2 * z.squaredNorm()) / (l * l);
       },
       [D](const RowVec<double>&) { return Mat<double>(2.0 * Mat<double>::Identity(D, D)); },
       [](const RowVec<double>& z) { return RowVec<double>(2.0 * z); }},
  };
}

// P points at radius r, directions from a Philox stream.
Mat<double> points_at_radius(Index P, Index D, double r, uint64_t seed) {
  PhiloxNoise<double> n(seed);
  Mat<double> z(P, D);
  n.normal(z);
  for (Index b = 0; b < P; ++b) z.row(b) *= r / z.row(b).norm();
  return z;
}

struct Item {
  std::string sweep, function;
  Index D;
  double radius;
  int n_probes;
  double eps;
};

struct Measurement {
  double true_rms, rel_fd_error, rel_probe_error, rel_rmse, rel_mean_error;
};

// Points depend only on (D, radius) so that every sweep compares the same points; probes on the item.
Measurement measure(const Item& it, Index P, int replicas, uint64_t point_seed, uint64_t seed) {
  TestFunction tf;
  for (auto& t : test_functions(it.D))
    if (t.name == it.function) tf = t;
  const Mat<double> z = points_at_radius(P, it.D, it.radius, point_seed);
  Vec<double> exact(P);
  for (Index b = 0; b < P; ++b) exact(b) = tf.laplacian(z.row(b));
  auto V = [&](const Mat<double>& pts) {
    Vec<double> v(pts.rows());
    for (Index i = 0; i < pts.rows(); ++i) v(i) = tf.f(pts.row(i));
    return v;
  };
  // The exact Hutchinson quadratic forms need H and z.grad f at each point.
  std::vector<Mat<double>> H(static_cast<size_t>(P));
  Vec<double> zg(P), lam(P);
  for (Index b = 0; b < P; ++b) {
    H[size_t(b)] = tf.hessian(z.row(b));
    zg(b) = z.row(b).dot(tf.gradient(z.row(b)));
    lam(b) = 2.0 / (1.0 - z.row(b).squaredNorm());
  }
  PhiloxNoise<double> probes_src(derive_seed(seed, 1));
  double fd2 = 0, pr2 = 0, tot2 = 0;
  Vec<double> mean_err = Vec<double>::Zero(P);
  for (int r = 0; r < replicas; ++r) {
    std::vector<Mat<double>> probes(size_t(it.n_probes), Mat<double>(P, it.D));
    for (auto& pr : probes) {
      probes_src.normal(pr);
      pr = pr.unaryExpr([](double x) { return x >= 0 ? 1.0 : -1.0; });  // Rademacher signs
    }
    const auto est = loss::hyperbolic_laplacian<double>(V, z, probes, it.eps);
    for (Index b = 0; b < P; ++b) {
      double q = 0;
      for (const auto& pr : probes) q += pr.row(b) * H[size_t(b)] * pr.row(b).transpose();
      const double hutch = (q / double(it.n_probes) + double(it.D - 2) * lam(b) * zg(b)) / (lam(b) * lam(b));
      const double e_fd = est.laplacian(b) - hutch, e_pr = hutch - exact(b), e = est.laplacian(b) - exact(b);
      fd2 += e_fd * e_fd, pr2 += e_pr * e_pr, tot2 += e * e;
      mean_err(b) += e / double(replicas);
    }
  }
  const double count = double(P) * double(replicas);
  const double rms_true = std::sqrt(exact.squaredNorm() / double(P));
  Measurement m;
  m.true_rms = rms_true;
  m.rel_fd_error = std::sqrt(fd2 / count) / rms_true;
  m.rel_probe_error = std::sqrt(pr2 / count) / rms_true;
  m.rel_rmse = std::sqrt(tot2 / count) / rms_true;
  m.rel_mean_error = std::sqrt(mean_err.squaredNorm() / double(P)) / rms_true;
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const RankSession ranks(argc, argv);
  int replicas = 200, points = 16;
  const StudyOptions opt = parse_cli(argc, argv, "laplacian",
                                     "Bias and variance of the Hutchinson finite-difference Laplace-Beltrami estimator.",
                                     [&](CLI::App& app) {
                                       app.add_option("--replicas", replicas, "independent probe sets per point")->check(CLI::Range(2, 1000000));
                                       app.add_option("--points", points, "points per radius")->check(CLI::Range(1, 100000));
                                     });
  return guarded(opt.study, [&] {
    if (opt.quick) replicas = 20, points = 4;
    const std::vector<Index> dims = {3, 16};
    const std::vector<double> radii = {0.1, 0.5, 0.9, 0.97};
    const std::vector<int> probe_counts = {1, 2, 3, 4, 8, 16, 32, 64};
    std::vector<double> epss;
    for (int k = 2; k <= 14; ++k) epss.push_back(std::pow(10.0, -0.5 * k));  // 1e-1 .. 1e-7
    const std::vector<std::string> functions = {"cosh_distance", "exp_linear", "quadratic"};
    std::vector<Item> items;
    for (const auto& f : functions)
      for (Index D : dims)
        for (double r : radii) {
          for (int n : probe_counts) items.push_back({"probes", f, D, r, n, loss::kLaplacianEps});
          for (double e : epss) items.push_back({"eps", f, D, r, 3, e});
        }
    std::vector<Measurement> res(items.size());
    Progress bar("laplacian", items.size());
    distributed_for(items.size(), opt.threads, [&](size_t i) {
      const uint64_t point_stream = uint64_t(items[i].D) * 1000 + uint64_t(std::lround(items[i].radius * 100));
      res[i] = measure(items[i], points, replicas, derive_seed(opt.seed ^ 0x5eedULL, point_stream), derive_seed(opt.seed, i));
      bar.advance();
    }, [&](size_t i) { return std::tie(res[i]); });

    OutputDir out(opt.out_dir);
    const CsvHeader header = make_header(opt, {{"replicas", replicas}, {"points_per_radius", points},
                                               {"reference_eps", loss::kLaplacianEps}, {"reference_probes", 3}});
    CsvWriter csv(out.path("errors.csv"), header,
                  {"sweep", "function", "D", "radius", "n_probes", "eps", "true_rms", "rel_fd_error", "rel_probe_error",
                   "rel_rmse", "rel_mean_error"});
    for (size_t i = 0; i < items.size(); ++i) {
      const Item& it = items[i];
      csv.row({it.sweep, it.function, int(it.D), it.radius, it.n_probes, it.eps, res[i].true_rms, res[i].rel_fd_error,
               res[i].rel_probe_error, res[i].rel_rmse, res[i].rel_mean_error});
    }
    csv.close();

    auto find = [&](const std::string& sweep, const std::string& f, Index D, double r, int n, double eps) {
      for (size_t i = 0; i < items.size(); ++i) {
        const Item& it = items[i];
        if (it.sweep == sweep && it.function == f && it.D == D && it.radius == r && it.n_probes == n &&
            std::abs(it.eps - eps) <= 1e-12 * eps)
          return res[i];
      }
      throw std::logic_error("laplacian: missing item");
    };
    std::vector<double> ns, stds;
    for (int n : probe_counts) ns.push_back(n), stds.push_back(find("probes", "exp_linear", 16, 0.5, n, loss::kLaplacianEps).rel_probe_error);
    // The eps with the smallest bias (truncation ~ eps^2 against rounding ~ u / eps^2).
    double best_eps = epss[0], best_bias = INFINITY;
    for (double e : epss) {
      const double b = find("eps", "cosh_distance", 16, 0.5, 3, e).rel_fd_error;
      if (b < best_bias) best_bias = b, best_eps = e;
    }
    const Measurement ref = find("probes", "exp_linear", 16, 0.5, 3, loss::kLaplacianEps);
    const Measurement ref_cosh = find("probes", "cosh_distance", 16, 0.5, 3, loss::kLaplacianEps);
    const Measurement quad = find("probes", "quadratic", 16, 0.5, 3, loss::kLaplacianEps);
    const Measurement edge = find("probes", "cosh_distance", 16, 0.97, 3, loss::kLaplacianEps);
    Summary s;
    s.add("probe_error_slope", log_log_fit(ns, stds).slope, "slope of log relative probe error against log n_probes (exp_linear, D=16, r=0.5)");
    s.add("reference_probe_error", ref.rel_probe_error, "relative probe (Hutchinson) error at the reference's n=3, eps=1e-3 (exp_linear, D=16, r=0.5)");
    s.add("reference_fd_error", ref.rel_fd_error, "relative finite-difference error at n=3, eps=1e-3 (exp_linear, D=16, r=0.5)");
    s.add("cosh_probe_error", ref_cosh.rel_probe_error, "relative probe error at n=3, eps=1e-3 (cosh_distance, D=16, r=0.5)");
    s.add("cosh_fd_error", ref_cosh.rel_fd_error, "relative finite-difference error at n=3, eps=1e-3 (cosh_distance, D=16, r=0.5)");
    s.add("quadratic_probe_error", quad.rel_probe_error, "relative probe error for the diagonal-Hessian quadratic (n=3, eps=1e-3, D=16)");
    s.add("best_eps", best_eps, "eps with the smallest finite-difference error (cosh_distance, n=3, D=16, r=0.5)");
    s.add("best_eps_fd_error", best_bias, "that smallest relative finite-difference error");
    s.add("boundary_fd_error", edge.rel_fd_error, "relative finite-difference error at r=0.97 with eps=1e-3 (cosh_distance, D=16)");
    s.add("boundary_probe_error", edge.rel_probe_error, "relative probe error at r=0.97 with eps=1e-3 (cosh_distance, D=16)");
    // The stencil point z + eps r has norm up to |z| + eps sqrt(D): past the boundary the function
    // is evaluated outside its domain (the reference does not guard against it).
    s.add("stencil_exit_eps_boundary", (1.0 - 0.97) / std::sqrt(16.0), "smallest eps whose stencil leaves the ball at r=0.97, D=16", 2);
    s.write(out, header);

    const auto csvp = out.path("errors.csv");
    Figure fp{"Hutchinson estimator: probe noise (eps = 1e-3, D = 16, r = 0.5)",
              {"number of probes n", "", true},
              {"relative error", "", true},
              {},
              {{-0.5, 1.0, stds[0], "slope -1/2"}},
              "top right"};
    for (const std::string f : {"cosh_distance", "exp_linear"}) {
      fp.series.push_back({csvp, "n_probes", "rel_probe_error", {{"sweep", "probes"}, {"function", f}, {"D", "16"}, {"radius", "0.5"}}, "", f + ": probe error"});
      fp.series.push_back({csvp, "n_probes", "rel_fd_error", {{"sweep", "probes"}, {"function", f}, {"D", "16"}, {"radius", "0.5"}}, "", f + ": finite-difference error"});
    }
    render(fp, out.path("error_vs_probes"));
    Figure fe{"Finite-difference step: truncation against rounding (n = 3, D = 16)",
              {"step eps", "", true},
              {"relative finite-difference error", "", true},
              {},
              {{2.0, 1e-2, find("eps", "cosh_distance", 16, 0.5, 3, 1e-2).rel_fd_error, "slope 2"},
               {-2.0, 1e-6, find("eps", "cosh_distance", 16, 0.5, 3, 1e-6).rel_fd_error, "slope -2"}},
              "bottom left"};
    for (const std::string f : {"cosh_distance", "exp_linear", "quadratic"})
      for (const std::string r : {"0.5", "0.97"})
        fe.series.push_back({csvp, "eps", "rel_fd_error", {{"sweep", "eps"}, {"function", f}, {"D", "16"}, {"radius", r}}, "", f + ", r = " + r});
    render(fe, out.path("error_vs_eps"));
    out.commit();
  });
}

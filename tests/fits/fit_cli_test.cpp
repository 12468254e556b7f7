// `cwm fit-hodge` and `cwm identify` end to end: the files they write hold the decomposition and
// the recovered parameters, and each class of bad input gets one line on stderr, exit code 1 and
// no output file.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/safetensors.hpp"
#include "support/run.hpp"

namespace cwm::test {
namespace {

const std::string kGolden = CWM_GOLDEN_DIR;

nlohmann::json hodge_summary(const std::string& path) {
  return nlohmann::json::parse(io::read(path).metadata.at("hodge_fit"));
}

TEST(CliFitHodge, DecomposesAnExactInBasisField) {
  Scratch s("fit_hodge_exact");
  const auto r = run_cwm("fit-hodge --field 'harmonic:omega=1.5+rotation-force:s=2' --dim 3 --samples 200 --degree 1 "
                         "--out " + (s / "fit.safetensors"),
                         s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("conservative"), std::string::npos);
  const auto j = hodge_summary(s / "fit.safetensors");
  EXPECT_LT(j["fit"]["residual"].get<double>(), 1e-6);
  EXPECT_LT(j["holdout"]["residual"].get<double>(), 1e-6);
  EXPECT_NEAR(j["holdout"]["sum_of_squares"].get<double>(), 1.0, 1e-6);  // omega^2 z is orthogonal to A z pointwise
  EXPECT_EQ(j["cost"]["parameters"].get<int>(), 4 + 3 * 4);
  const io::File f = io::read(s / "fit.safetensors");
  const Mat<double> field = io::as_matrix(f.at("samples.field"), "f", {200, 3});
  const Mat<double> sum = io::as_matrix(f.at("samples.conservative"), "c", {200, 3}) +
                          io::as_matrix(f.at("samples.solenoidal"), "s", {200, 3}) +
                          io::as_matrix(f.at("samples.residual"), "r", {200, 3});
  EXPECT_LT((sum - field).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(CliFitHodge, WorldModelReportsTheConservativityDefect) {
  Scratch s("fit_hodge_model");
  const auto r = run_cwm("fit-hodge --field world-model --weights " + kGolden +
                             "/tiny.weights.safetensors --part learned --chart 1 --samples 100 --degree 2 --out " +
                             (s / "fit.safetensors"),
                         s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = hodge_summary(s / "fit.safetensors");
  EXPECT_GT(j["conservativity_defect"]["defect_learned"].get<double>(), 0.0);
  EXPECT_NEAR(j["fit"]["sum_of_squares"].get<double>(), 1.0, 0.2);
}

TEST(CliIdentify, RecoversTheParametersOfItsExample) {
  Scratch s("identify");
  auto r = run_cwm("identify --write-example " + (s / "traj.safetensors") + " --steps 30", s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cwm("identify --data " + (s / "traj.safetensors") + " --params gamma,alpha,beta_curl,kick_weight --out " +
                  (s / "id.json"),
              s.dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(s / "id.json"));
  for (const char* p : {"gamma", "alpha", "beta_curl", "kick_weight"})
    EXPECT_NEAR(j["estimate"][p].get<double>(), j["truth"][p].get<double>(), 1e-6) << p;
  EXPECT_EQ(j["truth"]["kick_weight"].get<double>(), 1.5);
  EXPECT_TRUE(j["identifiable"].get<bool>());
}

struct BadCase {
  std::string args, message;
};

TEST(CliFits, BadInputsFailWithOneLine) {
  Scratch s("fits_bad");
  const std::string out = s / "out.file";
  {  // a trajectory file for the identify cases
    const auto r = run_cwm("identify --write-example " + (s / "traj.safetensors") + " --steps 3", s.dir);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const std::vector<BadCase> cases = {
      {"fit-hodge --field nosuch --degree 1 --out " + out, "unknown field"},
      {"fit-hodge --field harmonic --part learned --degree 1 --out " + out, "only for the world-model"},
      {"fit-hodge --field harmonic --radius 1.5 --degree 1 --out " + out, "radius"},
      {"fit-hodge --field harmonic --samples 0 --degree 1 --out " + out, "samples"},
      {"fit-hodge --field harmonic --boundary neumann --degree 1 --out " + out, "boundary"},
      {"fit-hodge --field 'world-model+harmonic' --degree 1 --out " + out, "on its own"},
      {"fit-hodge --field world-model --weights " + (s / "none.safetensors") + " --degree 1 --out " + out, "none.safetensors"},
      {"fit-hodge --field world-model --weights " + kGolden + "/tiny.weights.safetensors --chart 7 --degree 1 --out " + out,
       "chart 7"},
      {"identify --data " + (s / "traj.safetensors") + " --params gamma,mass --out " + out, "unknown parameter 'mass'"},
      {"identify --data " + (s / "traj.safetensors") + " --scheme 'B/2 Q' --out " + out, "column"},
      {"identify --data " + kGolden + "/tiny.weights.safetensors --out " + out, "not a trajectory file"},
      {"identify --out " + out, "--data is required"},
      {"identify --data " + (s / "traj.safetensors") + " --start gamma=x --out " + out, "not a finite number"},
      {"identify --write-example " + out + " --dt -1", "dt"},
  };
  for (const BadCase& c : cases) {
    const auto r = run_cwm(c.args, s.dir);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.err;
    EXPECT_EQ(r.err_lines(), 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
  }
}

}  // namespace
}  // namespace cwm::test

// Figures rendered by gnuplot from a small study CSV: both files exist and are real images,
// and gnuplot errors surface as exceptions.
#include <gtest/gtest.h>

#include <cmath>

#include "common/csv.hpp"
#include "common/figure.hpp"
#include "core/types.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::slurp;

fs::path write_errors_csv(const fs::path& dir) {
  const fs::path p = dir / "errors.csv";
  CsvWriter w(p, make_header("convergence", 7), {"scheme", "h", "error", "error_sd"});
  for (const char* scheme : {"baoab", "euler"})
    for (double h = 0.1; h > 0.005; h /= 2) {
      const double e = std::string(scheme) == "baoab" ? 0.5 * h * h : 0.3 * h;
      w.row({scheme, h, e, 0.1 * e});
    }
  w.close();
  return p;
}

Figure convergence_figure(const fs::path& csv) {
  Figure f;
  f.title = "strong error of the schemes";
  f.x = {"step size h", "", true, {}, {}};
  f.y = {"error", "", true, {}, {}};
  f.series.push_back({csv, "h", "error", {{"scheme", "baoab"}}, "error_sd", "BAOAB", Style::linespoints});
  f.series.push_back({csv, "h", "error", {{"scheme", "euler"}}, "", "Euler_1", Style::points});
  f.slopes.push_back({2, 0.1, 0.005, ""});
  f.slopes.push_back({1, 0.1, 0.03, "order 1"});
  return f;
}

bool starts_with_bytes(const fs::path& p, const std::string& magic) { return slurp(p).rfind(magic, 0) == 0; }

TEST(StudyFigure, RendersPngAndSvgFromACsv) {
  ScratchDir dir;
  const RenderedFigure r = render(convergence_figure(write_errors_csv(dir.path())), dir.path() / "order");
  EXPECT_EQ(r.png, dir.path() / "order.png");
  EXPECT_EQ(r.svg, dir.path() / "order.svg");
  ASSERT_TRUE(fs::exists(r.png));
  ASSERT_TRUE(fs::exists(r.svg));
  EXPECT_GT(fs::file_size(r.png), 5000u);  // a 900x600 plot with curves, not an empty canvas
  EXPECT_TRUE(starts_with_bytes(r.png, "\x89PNG\r\n\x1a\n"));
  const std::string svg = slurp(r.svg);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("BAOAB"), std::string::npos);
  EXPECT_NE(svg.find("Euler_1"), std::string::npos);  // legend text is not "enhanced" (no subscript)
  EXPECT_NE(svg.find("slope 2"), std::string::npos);
  EXPECT_NE(svg.find("order 1"), std::string::npos);
  // Only the figure files remain: the filtered copies lived in a temporary directory.
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++n;
  EXPECT_EQ(n, 3u);
}

TEST(StudyFigure, ScriptReadsColumnsByName) {
  const fs::path csv = "/data/errors.csv";
  Figure f = convergence_figure(csv);
  f.series[0].where.clear();
  const PlotInputs in{{csv, "/tmp/filtered.csv"}, {"record=2 format='%float64'", "record=2"}, 3.0, 0.5};
  const std::string s = gnuplot_script(f, in, "svg", "/out/x.svg");
  EXPECT_NE(s.find("set datafile separator ','"), std::string::npos) << s;
  EXPECT_NE(s.find("'/data/errors.csv' using (column(\"h\")):(column(\"error\")):(column(\"error_sd\")) with yerrorlines"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("'/tmp/filtered.csv' using (column(\"h\")):(column(\"error\")) with points"), std::string::npos) << s;
  EXPECT_NE(s.find("'-' binary record=2 format='%float64' using 1:2 with lines"), std::string::npos) << s;
  EXPECT_NE(s.find("set logscale x\nset format x '10^{%L}'"), std::string::npos) << s;  // 3 decades
  EXPECT_NE(s.find("set logscale y\nset format y '%g'"), std::string::npos) << s;       // half a decade
  // Every series has its own marker and dash besides its colour.
  EXPECT_NE(s.find("pt 7 ps 0.8 lw 1.5 lt 1 dt 1"), std::string::npos) << s;
  EXPECT_NE(s.find("pt 5 ps 0.8 lw 1.5 lt 2 dt 2"), std::string::npos) << s;
}

TEST(StudyFigure, AsymmetricIntervalsAreDrawnFromTheirTwoColumns) {
  const fs::path csv = "/data/errors.csv";
  Figure f = convergence_figure(csv);
  f.series[0].where.clear();
  f.series[0].y_error.clear();
  f.series[0].y_low = "lo", f.series[0].y_high = "hi";
  const PlotInputs in{{csv, "/tmp/filtered.csv"}, {"record=2 format='%float64'", "record=2"}, 3.0, 0.5};
  const std::string s = gnuplot_script(f, in, "svg", "/out/x.svg");
  EXPECT_NE(s.find("using (column(\"h\")):(column(\"error\")):(column(\"lo\")):(column(\"hi\")) with yerrorlines"),
            std::string::npos)
      << s;
  // One end alone, or an interval with a symmetric error too, is refused before gnuplot runs.
  ScratchDir dir;
  Figure one = convergence_figure(write_errors_csv(dir.path()));
  one.series[1].y_low = "error";
  EXPECT_THROW(render(one, dir.path() / "bad"), InputError);
  Figure both = convergence_figure(write_errors_csv(dir.path()));
  both.series[0].y_low = "error", both.series[0].y_high = "error";
  EXPECT_THROW(render(both, dir.path() / "bad"), InputError);
  EXPECT_FALSE(fs::exists(dir.path() / "bad.png"));
}

TEST(StudyFigure, MissingColumnsAndEmptySelectionsAreInputErrors) {
  ScratchDir dir;
  const fs::path csv = write_errors_csv(dir.path());
  Figure f = convergence_figure(csv);
  f.series[0].y = "no_such_column";
  EXPECT_THROW(render(f, dir.path() / "bad"), InputError);
  f = convergence_figure(csv);
  f.series[1].where = {{"scheme", "rk4"}};
  EXPECT_THROW(render(f, dir.path() / "bad"), InputError);
}

TEST(StudyFigure, GnuplotFailureThrows) {
  ScratchDir dir;
  Figure f = convergence_figure(write_errors_csv(dir.path()));
  f.key = "no_such_key_option";  // gnuplot rejects the `set key` line and exits non-zero
  try {
    render(f, dir.path() / "broken");
    FAIL() << "render() accepted a script gnuplot rejects";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("gnuplot failed"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cwm::study

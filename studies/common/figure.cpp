#include "common/figure.hpp"

#include <signal.h>
#include <stdlib.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <gnuplot-iostream.h>
#include <limits>
#include <sstream>
#include <iterator>
#include <stdexcept>

#include "common/csv.hpp"
#include "common/memory_files.hpp"
#include "core/types.hpp"
#include "distributed/communicator.hpp"

namespace cwm::study {
namespace fs = std::filesystem;
namespace {

// gnuplot single-quoted string: backslashes are literal, a quote is written twice.
std::string gq(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string axis_label(const Axis& a) { return a.unit.empty() ? a.label : a.label + " [" + a.unit + "]"; }

std::string range(const Axis& a) {
  if (!a.min && !a.max) return "";
  return "[" + (a.min ? format_double(*a.min) : std::string("*")) + ":" +
         (a.max ? format_double(*a.max) : std::string("*")) + "]";
}

std::string slope_title(const ReferenceSlope& s) {
  if (!s.title.empty()) return s.title;
  return "slope " + format_double(s.slope);
}

// A temporary directory removed with everything in it when this goes out of scope.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "cwm-figure-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a temporary directory for gnuplot");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// SIGPIPE ignored while in scope: if gnuplot dies on an error before reading all its input,
// our writes must fail quietly (and the exit status report the error), not kill the study.
class IgnoreSigpipe {
 public:
  IgnoreSigpipe() {
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    ::sigaction(SIGPIPE, &ignore, &previous_);
  }
  ~IgnoreSigpipe() { ::sigaction(SIGPIPE, &previous_, nullptr); }

 private:
  struct sigaction previous_ {};
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct PreparedSeries {
  fs::path data_file;
  double x_min = std::numeric_limits<double>::infinity();
  double x_max = -std::numeric_limits<double>::infinity();
  double y_min = std::numeric_limits<double>::infinity();
  double y_max = -std::numeric_limits<double>::infinity();
};

// Checks a series against its CSV, writes the filtered copy when it has a filter, and finds
// the x range of its plottable rows (finite, and positive on a log axis).
PreparedSeries prepare(const Figure& fig, const Series& s, size_t index, const fs::path& tmp) {
  const std::string name = "series " + std::to_string(index + 1) + (s.title.empty() ? "" : " '" + s.title + "'");
  CsvTable t = CsvTable::read(s.csv);
  if (s.y_low.empty() != s.y_high.empty() || (!s.y_low.empty() && !s.y_error.empty()))
    throw InputError("figure '" + fig.title + "' " + name + ": give an interval's two ends, or a symmetric error, not both");
  for (const std::string* col : {&s.x, &s.y, &s.y_error, &s.y_low, &s.y_high})
    if (!col->empty() && !t.has_column(*col))
      throw InputError("figure '" + fig.title + "' " + name + ": " + s.csv.string() + " has no column '" + *col + "'");
  for (const auto& [col, value] : s.where) {
    if (!t.has_column(col))
      throw InputError("figure '" + fig.title + "' " + name + ": " + s.csv.string() + " has no column '" + col + "'");
    t = t.where(col, value);
  }
  PreparedSeries p;
  p.data_file = s.csv;
  if (!s.where.empty()) {
    p.data_file = tmp / ("series" + std::to_string(index) + ".csv");
    std::ofstream out(p.data_file, std::ios::binary);
    out << t.to_text();
    if (!out) throw std::runtime_error("cannot write " + p.data_file.string());
  }
  size_t plottable = 0;
  for (size_t r = 0; r < t.rows(); ++r) {
    double x = 0, y = 0;
    if (!parse_double(t.cell(r, s.x), x) || !parse_double(t.cell(r, s.y), y)) continue;
    if (!std::isfinite(x) || !std::isfinite(y) || (fig.x.log && x <= 0) || (fig.y.log && y <= 0)) continue;
    ++plottable;
    p.x_min = std::min(p.x_min, x);
    p.x_max = std::max(p.x_max, x);
    p.y_min = std::min(p.y_min, y);
    p.y_max = std::max(p.y_max, y);
  }
  if (plottable == 0)
    throw InputError("figure '" + fig.title + "' " + name + " selects no plottable rows of " + s.csv.string());
  return p;
}

// Points of y = y0 (x/x0)^slope on [lo, hi]: two suffice when both axes are logarithmic.
std::vector<std::pair<double, double>> slope_points(const Figure& fig, const ReferenceSlope& s, double lo, double hi) {
  const int n = (fig.x.log && fig.y.log) ? 2 : 64;
  std::vector<std::pair<double, double>> pts;
  for (int i = 0; i < n; ++i) {
    const double f = static_cast<double>(i) / (n - 1);
    const double x = fig.x.log ? lo * std::pow(hi / lo, f) : lo + (hi - lo) * f;
    pts.emplace_back(x, s.y0 * std::pow(x / s.x0, s.slope));
  }
  return pts;
}

}  // namespace

bool gnuplot_has_pngcairo() {
  static const bool has = [] {
    FILE* pipe = popen("gnuplot -e 'set terminal' 2>&1 </dev/null", "r");
    if (!pipe) return false;
    std::string out;
    char buf[4096];
    size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
    pclose(pipe);
    return out.find("pngcairo") != std::string::npos;
  }();
  return has;
}

std::string gnuplot_script(const Figure& fig, const PlotInputs& in, const std::string& terminal,
                           const fs::path& output) {
  if (in.data_files.size() != fig.series.size() || in.slope_formats.size() != fig.slopes.size())
    throw std::logic_error("gnuplot_script: one data file per series and one format per slope");
  std::ostringstream g;
  g << "set encoding utf8\n"
    << "set datafile separator ','\n"
    << "set datafile commentschars '#'\n"
    << "set terminal " << terminal << "\n"
    << "set output " << gq(output.string()) << "\n";
  if (!fig.title.empty()) g << "set title " << gq(fig.title) << " noenhanced\n";
  g << "set xlabel " << gq(axis_label(fig.x)) << " noenhanced\n"
    << "set ylabel " << gq(axis_label(fig.y)) << " noenhanced\n";
  // Log axes spanning two decades or more get 10^k labels (gnuplot then ticks at powers of
  // ten); narrower ones keep %g, which stays right when gnuplot picks ticks between powers.
  if (fig.x.log) g << "set logscale x\nset format x " << (in.x_decades >= 2 ? "'10^{%L}'" : "'%g'") << "\n";
  if (fig.y.log) g << "set logscale y\nset format y " << (in.y_decades >= 2 ? "'10^{%L}'" : "'%g'") << "\n";
  if (!range(fig.x).empty()) g << "set xrange " << range(fig.x) << "\n";
  if (!range(fig.y).empty()) g << "set yrange " << range(fig.y) << "\n";
  g << "set grid\n"
    << "set key " << fig.key << " noenhanced\n";
  g << "plot ";
  for (size_t i = 0; i < fig.series.size(); ++i) {
    const Series& s = fig.series[i];
    if (i) g << ", \\\n     ";
    g << gq(in.data_files[i].string()) << " using (column(\"" << s.x << "\")):(column(\"" << s.y << "\"))";
    const bool err = !s.y_error.empty() || !s.y_low.empty();
    if (!s.y_error.empty()) g << ":(column(\"" << s.y_error << "\"))";
    if (!s.y_low.empty()) g << ":(column(\"" << s.y_low << "\")):(column(\"" << s.y_high << "\"))";
    // distinct_markers: a marker and a dash pattern per series besides the colour, so no two
    // series look alike even where gnuplot's eight colours repeat or the print is grey.
    static constexpr int kMarkers[] = {7, 5, 9, 11, 13, 15, 1, 2, 3, 4, 6, 8, 10, 12, 14};
    const std::string pt = fig.distinct_markers ? std::to_string(kMarkers[i % std::size(kMarkers)]) : "7";
    switch (s.style) {
      case Style::lines: g << (err ? " with yerrorlines pt -1" : " with lines"); break;
      case Style::points: g << (err ? " with yerrorbars pt " : " with points pt ") << pt << " ps 0.8"; break;
      case Style::linespoints: g << (err ? " with yerrorlines pt " : " with linespoints pt ") << pt << " ps 0.8"; break;
    }
    g << " lw 1.5 lt " << (i + 1);
    if (fig.distinct_markers) g << " dt " << (i % 5 + 1);
    g << (s.title.empty() ? std::string(" notitle") : " title " + gq(s.title));
  }
  for (size_t k = 0; k < fig.slopes.size(); ++k) {
    g << ", \\\n     '-' binary " << in.slope_formats[k] << " using 1:2 with lines dt " << (k + 2) << " lw 1.2 lc rgb 'gray40' title "
      << gq(slope_title(fig.slopes[k]));
  }
  g << "\n";
  return g.str();
}

RenderedFigure render(const Figure& fig, const fs::path& stem) {
  if (fig.series.empty()) throw InputError("figure '" + fig.title + "' has no series");
  // Under MPI only rank 0 draws (and publishes): nothing reads a figure back. The other ranks'
  // OutputDir is in memory, which holds CSVs only.
  if (!dist::is_root() || memory_files::held(stem))
    return {fs::path(stem.string() + ".png"), fs::path(stem.string() + ".svg")};
  TempDir tmp;
  PlotInputs in;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, y_lo = lo, y_hi = -lo;
  for (size_t i = 0; i < fig.series.size(); ++i) {
    const PreparedSeries p = prepare(fig, fig.series[i], i, tmp.path());
    in.data_files.push_back(p.data_file);
    lo = std::min(lo, p.x_min);
    hi = std::max(hi, p.x_max);
    y_lo = std::min(y_lo, p.y_min);
    y_hi = std::max(y_hi, p.y_max);
  }
  if (fig.x.log) in.x_decades = std::log10(hi / lo);
  if (fig.y.log) in.y_decades = std::log10(y_hi / y_lo);
  for (const auto& s : fig.slopes)
    if (!std::isfinite(s.slope) || !std::isfinite(s.x0) || !std::isfinite(s.y0) || (fig.x.log && s.x0 <= 0) ||
        (fig.y.log && s.y0 <= 0))
      throw InputError("figure '" + fig.title + "': reference slope through a point that cannot be drawn");

  RenderedFigure out{fs::path(stem.string() + ".png"), fs::path(stem.string() + ".svg")};
  const std::string png_terminal = std::string(gnuplot_has_pngcairo() ? "pngcairo" : "png") +
                                   " size 900,600 enhanced font 'Sans,11'";
  const std::string svg_terminal = "svg size 900,600 enhanced font 'Sans,11' background '#ffffff'";
  const fs::path err_file = tmp.path() / "stderr.txt";
  const fs::path status_file = tmp.path() / "status.txt";
  {
    IgnoreSigpipe guard;
    // gnuplot-iostream drops pclose's status, so the shell records gnuplot's exit code.
    Gnuplot gp("gnuplot 2>" + shell_quote(err_file.string()) + "; echo $? >" + shell_quote(status_file.string()));
    std::vector<std::vector<std::pair<double, double>>> slope_data;
    for (const auto& s : fig.slopes) {
      slope_data.push_back(slope_points(fig, s, lo, hi));
      in.slope_formats.push_back(gp.binFmt1d(slope_data.back(), "record"));
    }
    for (const auto& [terminal, file] : {std::pair{png_terminal, out.png}, std::pair{svg_terminal, out.svg}}) {
      gp << gnuplot_script(fig, in, terminal, file);
      for (const auto& d : slope_data) gp.sendBinary1d(d);
      gp << "set output\n";
    }
    gp << "exit\n";
  }  // ~Gnuplot waits for gnuplot (pclose)
  const std::string status = read_text(status_file);
  const std::string messages = read_text(err_file);
  if (status.empty() || std::stoi(status) != 0)
    throw std::runtime_error("gnuplot failed (exit status " + (status.empty() ? std::string("unknown") : status.substr(0, status.find('\n'))) +
                             ") drawing figure '" + fig.title + "': " + messages);
  if (messages.find("no valid points") != std::string::npos)
    throw std::runtime_error("gnuplot found no valid points drawing figure '" + fig.title + "': " + messages);
  for (const auto& f : {out.png, out.svg})
    if (!fs::exists(f) || fs::file_size(f) == 0)
      throw std::runtime_error("gnuplot exited cleanly but wrote no " + f.string());
  return out;
}

}  // namespace cwm::study

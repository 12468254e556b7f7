// Figures drawn from the study CSVs by gnuplot (through gnuplot-iostream). A figure is data, not
// code: the title, two axes, a list of series (which CSV, which columns, which rows) and
// optional reference slopes. render() writes <stem>.png (pngcairo, 900x600) and <stem>.svg.
// gnuplot reads the CSV files itself by column name, so a figure always shows exactly the
// committed numbers; series with a row filter read a filtered copy in a temporary directory.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cwm::study {

struct Axis {
  std::string label;           // "step size h"
  std::string unit;            // "" or e.g. "s"; drawn as "label [unit]"
  bool log = false;
  std::optional<double> min = std::nullopt;  // unset: autoscale
  std::optional<double> max = std::nullopt;
};

enum class Style { lines, points, linespoints };

struct Series {
  std::filesystem::path csv;
  std::string x;                 // column names in the CSV header
  std::string y;
  // Keep only rows whose column holds this value (text equality, or equal as numbers);
  // every pair must match.
  std::vector<std::pair<std::string, std::string>> where;
  std::string y_error;           // optional column of symmetric error bars
  std::string title;             // legend entry ("" = no entry)
  Style style = Style::linespoints;
  // Optional columns of an interval's ends (both or neither; not with y_error), drawn as error
  // bars: the Wilson intervals of a fraction are not symmetric about it. Last, so that the
  // aggregate initialisations above keep their meaning.
  std::string y_low = {}, y_high = {};  // initialisers: no -Wmissing-field-initializers at the old call sites
};

// The line y = y0 (x / x0)^slope over the x range of the data (dashed grey), the usual
// "order 1 / order 2" guides of a convergence plot.
struct ReferenceSlope {
  double slope = 1;
  double x0 = 1;
  double y0 = 1;
  std::string title;             // "" = "slope <slope>"
};

struct Figure {
  std::string title;
  Axis x;
  Axis y;
  std::vector<Series> series;
  std::vector<ReferenceSlope> slopes;
  std::string key = "top left";  // gnuplot `set key` placement
  // Each series its own marker and dash pattern besides its colour (gnuplot's eight colours
  // repeat within a plot of more series, and vanish in grey print). On for every figure.
  bool distinct_markers = true;
};

struct RenderedFigure {
  std::filesystem::path png;
  std::filesystem::path svg;
};

// Renders `figure` to <stem>.png and <stem>.svg (stem usually OutputDir::path("name")).
// Throws cwm::InputError when a series names a missing column or selects no rows, and
// std::runtime_error carrying gnuplot's messages when gnuplot exits non-zero.
RenderedFigure render(const Figure& figure, const std::filesystem::path& stem);

// What render() learns from the CSVs before it writes the gnuplot script.
struct PlotInputs {
  std::vector<std::filesystem::path> data_files;  // one per series: its CSV, or a filtered copy
  // One per reference slope: the format clause of its inline binary data ('-' binary, so the
  // CSV separator does not apply to it), gnuplot-iostream's binFmt1d, e.g. "format='%float64' record=2".
  std::vector<std::string> slope_formats;
  double x_decades = 0;  // log10(max/min) of the plotted data, for the log-axis tick labels
  double y_decades = 0;
};

// The gnuplot script render() sends for one terminal (exposed for tests and debugging).
std::string gnuplot_script(const Figure& figure, const PlotInputs& inputs, const std::string& terminal,
                           const std::filesystem::path& output);

// Whether the installed gnuplot has the pngcairo terminal (render() falls back to `png`).
bool gnuplot_has_pngcairo();

}  // namespace cwm::study

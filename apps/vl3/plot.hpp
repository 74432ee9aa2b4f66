// PNG line plots through gnuplot (Debian's gnuplot-nox): the data and the script are
// written beside the PNG, so a user can restyle a plot without rerunning anything.
#pragma once
#include <string>
#include <vector>

namespace vl3::app {

struct PlotSeries {
  std::string title;
  std::string colour;  // gnuplot colour name or #rrggbb
  std::vector<double> x, y;
  bool dashed = false;  // measured values: points; predicted: lines (dashed for a second set)
  bool points = false;
  bool scatter = false;  // points alone, not joined (settings of a sweep)
};

struct Plot {
  std::string title, xLabel = "ranks (N)", yLabel = "seconds";
  bool logX = true, logY = true;
  std::vector<PlotSeries> series;
};

// Writes `png`, plus `png` with .dat and .gp in place of .png. Throws vl3::Error when
// gnuplot is missing or fails (the .dat and .gp stay: they are complete).
void writePlot(const Plot& plot, const std::string& png);

}  // namespace vl3::app

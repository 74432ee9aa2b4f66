// Plot data as gnuplot data blocks (one index per series) and a script drawing them
// with pngcairo; the PNG is rendered to a temporary name and renamed when complete.
#include "plot.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vl3/error.hpp"

namespace vl3::app {
namespace {

std::string withExtension(const std::string& path, const std::string& extension) {
  std::filesystem::path p(path);
  p.replace_extension(extension);
  return p.string();
}

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return out + "\"";
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) fail(path, "cannot write the plot file");
}

}  // namespace

void writePlot(const Plot& plot, const std::string& png) {
  const std::string data = withExtension(png, ".dat"), script = withExtension(png, ".gp");
  std::ostringstream d;
  for (const auto& series : plot.series) {
    d << "# " << series.title << "\n";
    for (std::size_t i = 0; i < series.x.size(); ++i)
      if (!plot.logY || series.y[i] > 0) d << series.x[i] << " " << series.y[i] << "\n";
    d << "\n\n";
  }
  writeText(data, d.str());
  const std::string partial = png + ".partial";
  std::ostringstream g;
  g << "set terminal pngcairo size 900,600 font 'sans,11'\n"
    << "set output " << quoted(partial) << "\n"
    << "set title " << quoted(plot.title) << " noenhanced\n"
    << "set xlabel " << quoted(plot.xLabel) << "\nset ylabel " << quoted(plot.yLabel) << "\n"
    << "set key outside right top noenhanced\nset grid\n";
  if (plot.logX) g << "set logscale x 2\n";
  if (plot.logY) g << "set logscale y 10\nset format y '%g'\n";
  g << "plot ";
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    const auto& s = plot.series[i];
    g << (i ? ", \\\n     " : "") << quoted(data) << " index " << i << " using 1:2 with "
      << (s.scatter  ? "points pt 7 ps 1.2"
          : s.points ? "linespoints pt 7 ps 1.2"
                     : "lines")
      << " lw 2" << (s.dashed ? " dt 2" : "") << " lc rgb " << quoted(s.colour) << " title " << quoted(s.title);
  }
  g << "\n";
  writeText(script, g.str());
  const std::string command = "gnuplot " + quoted(script) + " 2>&1";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) fail(png, "cannot start gnuplot");
  std::string output;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  if (status != 0) {
    std::filesystem::remove(partial);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
      fail(png, "gnuplot is not installed (scripts/setup.sh installs gnuplot-nox); the data is in " + data +
                    " and the script in " + script);
    fail(png, "gnuplot failed: " + output);
  }
  std::filesystem::rename(partial, png);
}

}  // namespace vl3::app

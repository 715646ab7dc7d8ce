#pragma once
// Small SVG plots for the reports (line plots and labelled scatter plots), written by hand so
// that the tool needs no plotting library.

#include <string>
#include <vector>

#include "runtime/status.h"

namespace machtex {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  std::string color;                 // CSS colour; empty = from the palette
  bool lines = true;                 // connect the points
  bool markers = false;              // draw a dot at each point
  std::vector<std::string> point_labels;  // optional, one per point
};

struct PlotSpec {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  bool y_from_zero = true;  // include 0 in the y range
  int width = 720, height = 440;  // SVG user units
};

std::string svg_plot(const PlotSpec& spec);
Status write_svg_plot(const std::string& path, const PlotSpec& spec);

}  // namespace machtex

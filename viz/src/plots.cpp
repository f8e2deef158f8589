// The evaluation plots, drawn on the canvas (canvas.h).
#include <bisector/viz/plots.h>

#include <bisector/viz/canvas.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace bisector::viz {

using recognizer::eval_class;
using recognizer::eval_classes;
using recognizer::kRecallLevels;

namespace {

const Colour kBlack{0, 0, 0};
const Font kFont{"DejaVu Sans", 12};

Font sized(double size) { return {kFont.family, size}; }

// Distinct colours for up to 8 methods (ours first, drawn thicker).
const Colour kPalette[] = {{0.85, 0.10, 0.10}, {0.95, 0.55, 0.05}, {0.60, 0.30, 0.75},
                           {0.15, 0.35, 0.85}, {0.10, 0.60, 0.25}, {0.05, 0.65, 0.75},
                           {0.45, 0.45, 0.45}, {0.55, 0.35, 0.15}};

std::string fmt(const char* f, double v) {
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

Status write_pr_plot(const std::string& png, const std::vector<recognizer::MethodResult>& results) {
  const int pw = 440, ph = 380, cols = 2;
  const int nclasses = static_cast<int>(eval_classes().size());
  const int rows = (nclasses + cols - 1) / cols;
  const int legend_h = 30 + 18 * static_cast<int>((results.size() + 3) / 4);
  auto canvas = Canvas::create(pw * cols, ph * rows + legend_h);
  if (!canvas) return Error{canvas.error().message, png, {}, {}};
  Canvas& s = *canvas;
  for (int c = 0; c < nclasses; ++c) {
    const double ox = (c % cols) * pw + 55, oy = (c / cols) * ph + 35;
    const double w = pw - 80, h = ph - 85;
    int queries = 0;
    for (const auto& r : results)
      if (c < static_cast<int>(r.classes.size())) queries = std::max(queries, r.classes[c].queries);
    s.text({ox + w / 2, oy - 12},
           "(" + std::string(1, static_cast<char>('a' + c)) + ") " + eval_classes()[c] + "  (" +
               std::to_string(queries) + " queries)",
           sized(14), kBlack, Anchor::centre);
    // Axes and grid.
    for (int g = 0; g <= 5; ++g) {
      const double t = g / 5.0;
      s.stroke(Path()
                   .move_to({ox + t * w, oy})
                   .line_to({ox + t * w, oy + h})
                   .move_to({ox, oy + h - t * h})
                   .line_to({ox + w, oy + h - t * h}),
               {{0.88, 0.88, 0.88}, 1});
      s.text({ox + t * w, oy + h + 16}, fmt("%.1f", t), sized(11), kBlack, Anchor::centre);
      s.text({ox - 30, oy + h - t * h + 4}, fmt("%.1f", t), sized(11), kBlack);
    }
    s.stroke(Path().rect(ox, oy, w, h), {kBlack, 1});
    s.text({ox + w / 2, oy + h + 34}, "recall", sized(12), kBlack, Anchor::centre);
    s.text({ox - 38, oy + h / 2 + 25}, "precision", sized(12), kBlack, Anchor::left, -M_PI / 2);
    for (size_t m = results.size(); m-- > 0;) {  // ours (first) drawn last, on top
      const auto& r = results[m];
      if (c >= static_cast<int>(r.classes.size()) || r.classes[c].queries == 0) continue;
      const auto& p = r.classes[c].precision;
      std::vector<Point> line;
      for (int l = 0; l < kRecallLevels; ++l)
        line.push_back({ox + w * l / (kRecallLevels - 1), oy + h - h * p[l]});
      s.stroke(Path::polyline(line), {kPalette[m % 8], m == 0 ? 3.0 : 1.8});
    }
  }
  // Legend: method and its mAP.
  for (size_t m = 0; m < results.size(); ++m) {
    const double x = 20 + (m % 4) * (pw * cols - 40) / 4.0;
    const double y = ph * rows + 20 + 18 * static_cast<double>(m / 4);
    s.stroke(Path().move_to({x, y - 4}).line_to({x + 24, y - 4}),
             {kPalette[m % 8], m == 0 ? 3.0 : 1.8});
    s.text({x + 30, y}, results[m].method + "  mAP " + fmt("%.3f", results[m].map), sized(12),
           kBlack);
  }
  return s.write_png(png);
}

Status write_matrix_plot(const std::string& png, const std::string& title,
                         const recognizer::DistanceMatrix& d,
                         const std::vector<std::string>& labels) {
  const size_t n = labels.size();
  std::vector<std::string> order_classes = eval_classes();
  order_classes.push_back("other");
  std::vector<size_t> order;
  std::vector<std::pair<std::string, size_t>> groups;  // class, first position
  for (const auto& c : order_classes) {
    const size_t first = order.size();
    for (size_t i = 0; i < n; ++i)
      if (eval_class(labels[i]) == c) order.push_back(i);
    if (order.size() > first) groups.emplace_back(c, first);
  }
  // Grey scale up to the 95th percentile of the finite off-diagonal distances.
  std::vector<double> all;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      if (std::isfinite(d[i][j])) all.push_back(d[i][j]);
  double scale = 1.0;
  if (!all.empty()) {
    std::sort(all.begin(), all.end());
    scale = std::max(all[static_cast<size_t>(0.95 * (all.size() - 1))], 1e-300);
  }
  const int side = 600, margin_l = 90, margin_t = 60;
  auto canvas = Canvas::create(side + margin_l + 20, side + margin_t + 20);
  if (!canvas) return Error{canvas.error().message, png, {}, {}};
  Canvas& s = *canvas;
  const double cell = n ? static_cast<double>(side) / n : side;
  for (size_t a = 0; a < n; ++a)
    for (size_t b = 0; b < n; ++b) {
      const double v = d[order[a]][order[b]];
      const double g = std::isfinite(v) ? 1.0 - std::clamp(v / scale, 0.0, 1.0) : 0.0;
      s.fill(Path().rect(margin_l + b * cell, margin_t + a * cell, cell + 0.5, cell + 0.5),
             {g, g, g});
    }
  for (const auto& [c, first] : groups) {
    const double p = first * cell;
    s.stroke(Path()
                 .move_to({margin_l + p, double(margin_t)})
                 .line_to({margin_l + p, double(margin_t + side)})
                 .move_to({double(margin_l), margin_t + p})
                 .line_to({double(margin_l + side), margin_t + p}),
             {{0.9, 0.1, 0.1}, 1.5});
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const size_t end = g + 1 < groups.size() ? groups[g + 1].second : n;
    const double mid = (groups[g].second + end) / 2.0 * cell;
    s.text({6, margin_t + mid + 4}, groups[g].first, sized(11), kBlack);
  }
  s.text({margin_l + side / 2.0, 24}, title, sized(15), kBlack, Anchor::centre);
  s.text({margin_l + side / 2.0, 44},
         std::to_string(n) + " clips sorted by class; brighter = closer (white 0, black >= " +
             fmt("%.3g", scale) + ")",
         sized(11), kBlack, Anchor::centre);
  return s.write_png(png);
}

}  // namespace bisector::viz

// The evaluation plots, drawn with Cairo (the only file that includes cairo.h).
#include <bisector/recognizer/eval.h>

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace bisector::recognizer {

namespace {

struct Surface {
  cairo_surface_t* s;
  cairo_t* cr;
  Surface(int w, int h)
      : s(cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h)), cr(cairo_create(s)) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  }
  ~Surface() {
    cairo_destroy(cr);
    cairo_surface_destroy(s);
  }
  Status save(const std::string& path) {
    cairo_surface_flush(s);
    if (cairo_surface_write_to_png(s, path.c_str()) != CAIRO_STATUS_SUCCESS)
      return Error{"cannot write the PNG", path, {}, {}};
    return {};
  }
  void text(double x, double y, const std::string& t, double size, bool centre = false) {
    cairo_set_font_size(cr, size);
    cairo_text_extents_t e;
    cairo_text_extents(cr, t.c_str(), &e);
    cairo_move_to(cr, centre ? x - e.width / 2 - e.x_bearing : x, y);
    cairo_show_text(cr, t.c_str());
  }
};

// Distinct colours for up to 8 methods (ours first, drawn thicker).
const double kPalette[][3] = {{0.85, 0.10, 0.10}, {0.95, 0.55, 0.05}, {0.60, 0.30, 0.75},
                              {0.15, 0.35, 0.85}, {0.10, 0.60, 0.25}, {0.05, 0.65, 0.75},
                              {0.45, 0.45, 0.45}, {0.55, 0.35, 0.15}};

std::string fmt(const char* f, double v) {
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

Status write_pr_plot(const std::string& png, const std::vector<MethodResult>& results) {
  const int pw = 440, ph = 380, cols = 2;
  const int nclasses = static_cast<int>(eval_classes().size());
  const int rows = (nclasses + cols - 1) / cols;
  const int legend_h = 30 + 18 * static_cast<int>((results.size() + 3) / 4);
  Surface s(pw * cols, ph * rows + legend_h);
  cairo_t* cr = s.cr;
  for (int c = 0; c < nclasses; ++c) {
    const double ox = (c % cols) * pw + 55, oy = (c / cols) * ph + 35;
    const double w = pw - 80, h = ph - 85;
    cairo_set_source_rgb(cr, 0, 0, 0);
    int queries = 0;
    for (const auto& r : results)
      if (c < static_cast<int>(r.classes.size())) queries = std::max(queries, r.classes[c].queries);
    s.text(ox + w / 2, oy - 12,
           "(" + std::string(1, static_cast<char>('a' + c)) + ") " + eval_classes()[c] + "  (" +
               std::to_string(queries) + " queries)",
           14, true);
    // Axes and grid.
    cairo_set_line_width(cr, 1);
    for (int g = 0; g <= 5; ++g) {
      const double t = g / 5.0;
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      cairo_move_to(cr, ox + t * w, oy);
      cairo_line_to(cr, ox + t * w, oy + h);
      cairo_move_to(cr, ox, oy + h - t * h);
      cairo_line_to(cr, ox + w, oy + h - t * h);
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      s.text(ox + t * w, oy + h + 16, fmt("%.1f", t), 11, true);
      s.text(ox - 30, oy + h - t * h + 4, fmt("%.1f", t), 11);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_rectangle(cr, ox, oy, w, h);
    cairo_stroke(cr);
    s.text(ox + w / 2, oy + h + 34, "recall", 12, true);
    cairo_save(cr);
    cairo_move_to(cr, ox - 38, oy + h / 2 + 25);
    cairo_rotate(cr, -M_PI / 2);
    cairo_set_font_size(cr, 12);
    cairo_show_text(cr, "precision");
    cairo_restore(cr);
    for (size_t m = results.size(); m-- > 0;) {  // ours (first) drawn last, on top
      const auto& r = results[m];
      if (c >= static_cast<int>(r.classes.size()) || r.classes[c].queries == 0) continue;
      const auto& p = r.classes[c].precision;
      const auto* col = kPalette[m % 8];
      cairo_set_source_rgb(cr, col[0], col[1], col[2]);
      cairo_set_line_width(cr, m == 0 ? 3.0 : 1.8);
      for (int l = 0; l < kRecallLevels; ++l) {
        const double x = ox + w * l / (kRecallLevels - 1), y = oy + h - h * p[l];
        if (l == 0)
          cairo_move_to(cr, x, y);
        else
          cairo_line_to(cr, x, y);
      }
      cairo_stroke(cr);
    }
  }
  // Legend: method and its mAP.
  for (size_t m = 0; m < results.size(); ++m) {
    const double x = 20 + (m % 4) * (pw * cols - 40) / 4.0;
    const double y = ph * rows + 20 + 18 * static_cast<double>(m / 4);
    const auto* col = kPalette[m % 8];
    cairo_set_source_rgb(cr, col[0], col[1], col[2]);
    cairo_set_line_width(cr, m == 0 ? 3.0 : 1.8);
    cairo_move_to(cr, x, y - 4);
    cairo_line_to(cr, x + 24, y - 4);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    s.text(x + 30, y, results[m].method + "  mAP " + fmt("%.3f", results[m].map), 12);
  }
  return s.save(png);
}

Status write_matrix_plot(const std::string& png, const std::string& title, const DistanceMatrix& d,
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
  Surface s(side + margin_l + 20, side + margin_t + 20);
  cairo_t* cr = s.cr;
  const double cell = n ? static_cast<double>(side) / n : side;
  for (size_t a = 0; a < n; ++a)
    for (size_t b = 0; b < n; ++b) {
      const double v = d[order[a]][order[b]];
      const double g = std::isfinite(v) ? 1.0 - std::clamp(v / scale, 0.0, 1.0) : 0.0;
      cairo_set_source_rgb(cr, g, g, g);
      cairo_rectangle(cr, margin_l + b * cell, margin_t + a * cell, cell + 0.5, cell + 0.5);
      cairo_fill(cr);
    }
  cairo_set_source_rgb(cr, 0.9, 0.1, 0.1);
  cairo_set_line_width(cr, 1.5);
  for (const auto& [c, first] : groups) {
    const double p = first * cell;
    cairo_move_to(cr, margin_l + p, margin_t);
    cairo_line_to(cr, margin_l + p, margin_t + side);
    cairo_move_to(cr, margin_l, margin_t + p);
    cairo_line_to(cr, margin_l + side, margin_t + p);
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  for (size_t g = 0; g < groups.size(); ++g) {
    const size_t end = g + 1 < groups.size() ? groups[g + 1].second : n;
    const double mid = (groups[g].second + end) / 2.0 * cell;
    s.text(6, margin_t + mid + 4, groups[g].first, 11);
  }
  s.text(margin_l + side / 2.0, 24, title, 15, true);
  s.text(margin_l + side / 2.0, 44,
         std::to_string(n) + " clips sorted by class; brighter = closer (white 0, black >= " +
             fmt("%.3g", scale) + ")",
         11, true);
  return s.save(png);
}

}  // namespace bisector::recognizer

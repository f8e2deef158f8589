// Paths: the canvas's geometry, independent of how it is drawn.
#include <bisector/viz/canvas.h>

namespace bisector::viz {

Path& Path::move_to(Point p) {
  steps_.push_back({Op::move, p});
  return *this;
}

Path& Path::line_to(Point p) {
  steps_.push_back({Op::line, p});
  return *this;
}

Path& Path::close() {
  steps_.push_back({Op::close, {}});
  return *this;
}

Path& Path::rect(double x, double y, double w, double h) {
  return move_to({x, y}).line_to({x + w, y}).line_to({x + w, y + h}).line_to({x, y + h}).close();
}

Path Path::polyline(const std::vector<Point>& pts) {
  Path p;
  for (size_t i = 0; i < pts.size(); ++i) i ? p.line_to(pts[i]) : p.move_to(pts[i]);
  return p;
}

Path Path::polygon(const std::vector<Point>& pts) {
  Path p = polyline(pts);
  if (!pts.empty()) p.close();
  return p;
}

}  // namespace bisector::viz

// The canvas of a build without Cairo (BISECTOR_WITH_CAIRO=OFF): every drawing entry point
// returns the error that says so; the rest of bisector works as ever.
#include <bisector/viz/canvas.h>

namespace bisector::viz {
namespace {

Error no_cairo(const std::string& where = {}) {
  return Error{
      "drawing needs Cairo: this bisector was built with BISECTOR_WITH_CAIRO=OFF", where, {}, {}};
}

}  // namespace

struct Canvas::Impl {};

Status drawing_available() { return no_cairo(); }

Result<Canvas> Canvas::create(int, int, Colour, bool) { return no_cairo(); }
Result<Image> read_png(const std::string& path) { return no_cairo(path); }

// No Canvas is ever made: the members below are never reached.
Canvas::Canvas(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Canvas::~Canvas() = default;
Canvas::Canvas(Canvas&&) noexcept = default;
Canvas& Canvas::operator=(Canvas&&) noexcept = default;
int Canvas::width() const { return 0; }
int Canvas::height() const { return 0; }
void Canvas::stroke(const Path&, const Pen&) {}
void Canvas::fill(const Path&, const Colour&, double) {}
void Canvas::text(Point, const std::string&, const Font&, const Colour&, Anchor, double) {}
void Canvas::clip(double, double, double, double) {}
void Canvas::unclip() {}
Status Canvas::write_png(const std::string& path) { return no_cairo(path); }

}  // namespace bisector::viz

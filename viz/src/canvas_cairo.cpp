// The Cairo adapter: the only file of bisector that includes cairo.h. Canvas and PNG reading
// on Cairo image surfaces (RGB24, or ARGB32 with an alpha channel).
#include <bisector/viz/canvas.h>

#include <cairo.h>

#include <algorithm>

namespace bisector::viz {

struct Canvas::Impl {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  ~Impl() {
    if (cr) cairo_destroy(cr);
    if (surface) cairo_surface_destroy(surface);
  }
  void set(const Colour& c) {
    if (c.a >= 1.0)
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
    else
      cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a);
  }
  void trace(const Path& path) {
    for (const Path::Step& s : path.steps()) {
      if (s.op == Path::Op::move)
        cairo_move_to(cr, s.p.x, s.p.y);
      else if (s.op == Path::Op::line)
        cairo_line_to(cr, s.p.x, s.p.y);
      else
        cairo_close_path(cr);
    }
  }
};

Status drawing_available() { return {}; }

Result<Canvas> Canvas::create(int w, int h, Colour background, bool alpha) {
  if (w < 1 || h < 1 || w > 32767 || h > 32767)
    return Error{"canvas size " + std::to_string(w) + " x " + std::to_string(h) +
                     " is outside 1..32767 pixels",
                 {},
                 {},
                 {}};
  auto impl = std::make_unique<Impl>();
  impl->surface =
      cairo_image_surface_create(alpha ? CAIRO_FORMAT_ARGB32 : CAIRO_FORMAT_RGB24, w, h);
  impl->cr = cairo_create(impl->surface);
  if (cairo_status(impl->cr) != CAIRO_STATUS_SUCCESS)
    return Error{
        std::string("cannot make a canvas: ") + cairo_status_to_string(cairo_status(impl->cr)),
        {},
        {},
        {}};
  impl->set(background);
  cairo_paint(impl->cr);
  return Canvas(std::move(impl));
}

Canvas::Canvas(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Canvas::~Canvas() = default;
Canvas::Canvas(Canvas&&) noexcept = default;
Canvas& Canvas::operator=(Canvas&&) noexcept = default;

int Canvas::width() const { return cairo_image_surface_get_width(impl_->surface); }
int Canvas::height() const { return cairo_image_surface_get_height(impl_->surface); }

void Canvas::stroke(const Path& path, const Pen& pen) {
  cairo_t* cr = impl_->cr;
  impl_->trace(path);
  impl_->set(pen.colour);
  cairo_set_line_width(cr, pen.width);
  cairo_set_line_cap(cr, pen.round_caps ? CAIRO_LINE_CAP_ROUND : CAIRO_LINE_CAP_BUTT);
  cairo_stroke(cr);
}

void Canvas::fill(const Path& path, const Colour& colour, double outline) {
  cairo_t* cr = impl_->cr;
  impl_->trace(path);
  impl_->set(colour);
  if (outline > 0) {
    cairo_fill_preserve(cr);
    cairo_set_line_width(cr, outline);
    cairo_stroke(cr);
  } else {
    cairo_fill(cr);
  }
}

void Canvas::text(Point at, const std::string& text, const Font& font, const Colour& colour,
                  Anchor anchor, double angle) {
  cairo_t* cr = impl_->cr;
  cairo_save(cr);
  impl_->set(colour);
  cairo_select_font_face(cr, font.family.c_str(), CAIRO_FONT_SLANT_NORMAL,
                         CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, font.size);
  double x = at.x;
  if (anchor == Anchor::centre) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, text.c_str(), &e);
    x -= e.width / 2 + e.x_bearing;
  }
  cairo_move_to(cr, x, at.y);
  if (angle != 0.0) cairo_rotate(cr, angle);
  cairo_show_text(cr, text.c_str());
  cairo_restore(cr);
}

void Canvas::clip(double x, double y, double w, double h) {
  cairo_save(impl_->cr);
  cairo_rectangle(impl_->cr, x, y, w, h);
  cairo_clip(impl_->cr);
}

void Canvas::unclip() { cairo_restore(impl_->cr); }

Status Canvas::write_png(const std::string& path) {
  cairo_surface_flush(impl_->surface);
  const cairo_status_t st = cairo_surface_write_to_png(impl_->surface, path.c_str());
  if (st != CAIRO_STATUS_SUCCESS)
    return Error{std::string("cannot write PNG: ") + cairo_status_to_string(st), path, {}, {}};
  return {};
}

Result<Image> read_png(const std::string& path) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  const cairo_status_t st = cairo_surface_status(s);
  if (st != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(s);
    return Error{std::string("cannot read PNG: ") + cairo_status_to_string(st), path, {}, {}};
  }
  cairo_surface_flush(s);
  Image img;
  img.width = cairo_image_surface_get_width(s);
  img.height = cairo_image_surface_get_height(s);
  const bool alpha = cairo_image_surface_get_format(s) == CAIRO_FORMAT_ARGB32;
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  img.pixels.resize(static_cast<size_t>(img.width) * img.height);
  // Cairo's pixels are native-endian 32-bit words, premultiplied by alpha.
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      uint32_t v;
      std::copy_n(data + static_cast<size_t>(y) * stride + 4 * x, 4,
                  reinterpret_cast<unsigned char*>(&v));
      const uint8_t a = alpha ? static_cast<uint8_t>(v >> 24) : 255;
      auto un = [a](uint32_t c) {
        return static_cast<uint8_t>(a == 0 ? 0 : std::min<uint32_t>(255, (c * 255 + a / 2) / a));
      };
      img.pixels[static_cast<size_t>(y) * img.width + x] = {un((v >> 16) & 255), un((v >> 8) & 255),
                                                            un(v & 255), a};
    }
  cairo_surface_destroy(s);
  return img;
}

}  // namespace bisector::viz

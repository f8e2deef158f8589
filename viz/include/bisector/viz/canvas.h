// A raster canvas in our own types (points, colours, paths, pens, fonts) that writes PNG files:
// what every picture of viz/ draws on. Implemented by the one Cairo adapter
// (src/canvas_cairo.cpp, the only file that includes cairo.h); in a build without Cairo
// (BISECTOR_WITH_CAIRO=OFF) creating a canvas is an error that says so, and nothing else
// changes.
#pragma once

#include <bisector/result.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bisector::viz {

/// Pixels, x to the right, y down, (0, 0) the top-left corner of the top-left pixel.
struct Point {
  double x = 0.0, y = 0.0;
};

/// Red, green, blue and opacity, each 0..1.
struct Colour {
  double r = 0.0, g = 0.0, b = 0.0, a = 1.0;
};

/// A sequence of straight sub-paths: each starts with move_to; close() joins its end to its
/// start. One path may hold several sub-paths (a grid stroked at once).
class Path {
 public:
  enum class Op : uint8_t { move, line, close };
  struct Step {
    Op op;
    Point p;
  };
  Path& move_to(Point p);
  Path& line_to(Point p);
  Path& close();
  /// A closed axis-aligned rectangle, corner (x, y), size w x h.
  Path& rect(double x, double y, double w, double h);
  /// The open polyline through `pts` / the closed polygon of `pts` (empty `pts`: no sub-path).
  static Path polyline(const std::vector<Point>& pts);
  static Path polygon(const std::vector<Point>& pts);
  const std::vector<Step>& steps() const { return steps_; }

 private:
  std::vector<Step> steps_;
};

/// How a path is stroked: colour, width in pixels, and round or butt line ends.
struct Pen {
  Colour colour;
  double width = 1.0;
  bool round_caps = false;
};

enum class Anchor { left, centre };  ///< where a text's x is: its start, or its middle

struct Font {
  std::string family = "sans-serif";
  double size = 12.0;  ///< pixels
};

/// What this build can draw: ok, or the error every drawing call returns without Cairo.
Status drawing_available();

/// An 8-bit RGBA pixel (not premultiplied).
struct Rgba8 {
  uint8_t r = 0, g = 0, b = 0, a = 0;
};

/// A picture read back from a PNG (tests, checks): #height rows of #width pixels.
struct Image {
  int width = 0, height = 0;
  std::vector<Rgba8> pixels;  ///< row-major
  const Rgba8& at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x]; }
};
/// Reads a PNG; errors name the file (and say so without Cairo).
Result<Image> read_png(const std::string& path);

class Canvas {
 public:
  /// A w x h canvas painted with `background`. `alpha` keeps an alpha channel (an RGBA PNG);
  /// without it the PNG is RGB. Errors: sizes outside 1..32767, or no Cairo in this build.
  static Result<Canvas> create(int w, int h, Colour background = {1, 1, 1, 1}, bool alpha = false);
  ~Canvas();
  Canvas(Canvas&&) noexcept;
  Canvas& operator=(Canvas&&) noexcept;

  int width() const;
  int height() const;

  void stroke(const Path& path, const Pen& pen);
  /// Fills `path`; with `outline` > 0 also strokes its edge that wide in the same colour (so
  /// that neighbouring polygons leave no hairline gaps).
  void fill(const Path& path, const Colour& colour, double outline = 0.0);
  /// `text` with its baseline at `at.y`, turned by `angle` radians (negative: counter-clockwise
  /// on screen) about `at`.
  void text(Point at, const std::string& text, const Font& font, const Colour& colour,
            Anchor anchor = Anchor::left, double angle = 0.0);
  /// Restricts drawing to a rectangle until unclip().
  void clip(double x, double y, double w, double h);
  void unclip();

  /// Writes the PNG; errors name the file.
  Status write_png(const std::string& path);

 private:
  struct Impl;
  explicit Canvas(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::viz

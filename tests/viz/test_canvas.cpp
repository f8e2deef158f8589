// The canvas (the Cairo adapter): what is drawn is in the PNG written, read back pixel by pixel.
#include <bisector/viz/canvas.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::viz;

namespace {

std::string tmp(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  return std::string(BISECTOR_TEST_TMP) + "/" + name;
}

std::string head(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<size_t>(in.gcount()));
  return s;
}

}  // namespace

TEST_CASE("paths hold their sub-paths in order", "[viz][canvas]") {
  const Path p = Path().move_to({1, 2}).line_to({3, 4}).close().rect(0, 0, 2, 1);
  REQUIRE(p.steps().size() == 8);
  CHECK(p.steps()[0].op == Path::Op::move);
  CHECK(p.steps()[2].op == Path::Op::close);
  CHECK(p.steps()[3].op == Path::Op::move);
  CHECK(p.steps()[5].p.x == 2);
  CHECK(p.steps()[5].p.y == 1);
  CHECK(Path::polygon({}).steps().empty());
  CHECK(Path::polygon({{0, 0}, {1, 0}, {1, 1}}).steps().back().op == Path::Op::close);
}

TEST_CASE("a drawn canvas writes a PNG with what was drawn", "[viz][canvas]") {
  if (!drawing_available().ok()) {
    // A build without Cairo: every drawing entry point says why.
    CHECK_THAT(drawing_available().error().message, Catch::Contains("BISECTOR_WITH_CAIRO=OFF"));
    CHECK_FALSE(Canvas::create(10, 10).ok());
    return;
  }
  auto c = Canvas::create(40, 30);
  REQUIRE(c.ok());
  CHECK(c->width() == 40);
  CHECK(c->height() == 30);
  c->fill(Path().rect(0, 0, 20, 30), {1, 0, 0});                          // left half red
  c->stroke(Path().move_to({20, 15}).line_to({40, 15}), {{0, 0, 1}, 4});  // a blue line
  c->text({22, 8}, "x", {}, {0, 0, 0});
  const std::string png = tmp("canvas.png");
  REQUIRE(c->write_png(png).ok());
  CHECK(head(png, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  auto img = read_png(png);
  REQUIRE(img.ok());
  CHECK(img->width == 40);
  CHECK(img->height == 30);
  const Rgba8 red = img->at(5, 5), white = img->at(35, 28), blue = img->at(30, 15);
  CHECK((red.r == 255 && red.g == 0 && red.b == 0 && red.a == 255));
  CHECK((white.r == 255 && white.g == 255 && white.b == 255));
  CHECK((blue.r == 0 && blue.g == 0 && blue.b == 255));
}

TEST_CASE("a canvas with alpha keeps translucent fills translucent", "[viz][canvas]") {
  if (!drawing_available().ok()) return;
  auto c = Canvas::create(8, 8, {0, 0, 0, 0}, /*alpha=*/true);
  REQUIRE(c.ok());
  c->fill(Path().rect(0, 0, 8, 8), {0, 1, 0, 0.5});
  const std::string png = tmp("canvas_alpha.png");
  REQUIRE(c->write_png(png).ok());
  auto img = read_png(png);
  REQUIRE(img.ok());
  const Rgba8 p = img->at(4, 4);
  CHECK(p.a == Approx(128).margin(1));
  CHECK(p.g == 255);
  CHECK(p.r == 0);
}

TEST_CASE("canvas errors name what failed", "[viz][canvas]") {
  CHECK_FALSE(Canvas::create(0, 10).ok());
  CHECK_FALSE(read_png(tmp("no-such.png")).ok());
  if (!drawing_available().ok()) return;
  auto c = Canvas::create(4, 4);
  REQUIRE(c.ok());
  const Status st = c->write_png("/nonexistent-dir/x.png");
  REQUIRE_FALSE(st.ok());
  CHECK(st.error().where == "/nonexistent-dir/x.png");
}

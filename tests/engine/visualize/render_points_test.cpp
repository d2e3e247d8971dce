#include "engine/visualize/render_points.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>

namespace symscan {
namespace {

using Rgb = std::array<std::uint8_t, 3>;
constexpr Rgb kWhite{255, 255, 255};

Rgb Pixel(const Image& img, int x, int y) {
  const std::size_t k = 3 * (static_cast<std::size_t>(y) * img.width + x);
  return {img.rgb[k], img.rgb[k + 1], img.rgb[k + 2]};
}

std::size_t Count(const Image& img, const Rgb& c) {
  std::size_t n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += Pixel(img, x, y) == c ? 1 : 0;
  return n;
}

// One-pixel points without normals.
RenderLayer Layer(std::vector<Eigen::Vector3f> positions, std::vector<Rgb> colors, bool on_top = false) {
  RenderLayer l;
  l.positions = std::move(positions);
  l.colors = std::move(colors);
  l.splat_radius_px = 0;
  l.on_top = on_top;
  return l;
}

// One-pixel points drawn on top in their own colour (no shading).
RenderLayer Flat(std::vector<Eigen::Vector3f> positions, std::vector<Rgb> colors) {
  return Layer(std::move(positions), std::move(colors), true);
}

TEST(RenderPointsTest, TheImageIsAsWideAsAskedAndAsTallAsTheBoundsAspect) {
  // Front view: x to the right, z up. 1 m wide and 0.5 m tall at 200 px: 184 px per metre
  // inside the 8 px margins.
  auto img = RenderPoints({Flat({{0, 0, 0}, {1, 5, 0.5f}}, {{255, 0, 0}})}, {.width = 200});
  ASSERT_TRUE(img.ok()) << img.status().ToString();
  EXPECT_EQ(img->width, 200);
  EXPECT_EQ(img->height, 92 + 16);
  ASSERT_EQ(img->rgb.size(), 200u * img->height * 3);
  EXPECT_EQ(Pixel(*img, 8, img->height - 9), (Rgb{255, 0, 0}));  // (0, 0): bottom left
  EXPECT_EQ(Pixel(*img, 192, img->height - 9 - 92), (Rgb{255, 0, 0}));  // (1, 0.5): top right
  EXPECT_EQ(Count(*img, kWhite), 200u * img->height - 2);  // the rest is background
}

TEST(RenderPointsTest, EachViewHasItsOwnAxes) {
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}, {1, 1, 1}, {1, 0, 0}};
  const std::vector<Rgb> c = {{1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  // Where point 2, (1, 0, 0), lands relative to the image corners.
  auto top = RenderPoints({Flat(p, c)}, {.width = 100, .view = RenderView::kTop});  // x right, y up
  ASSERT_TRUE(top.ok());
  EXPECT_EQ(Pixel(*top, 92, top->height - 9), (Rgb{3, 3, 3}));  // bottom right
  auto back = RenderPoints({Flat(p, c)}, {.width = 100, .view = RenderView::kBack});  // -x right, z up
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(Pixel(*back, 8, back->height - 9), (Rgb{3, 3, 3}));  // bottom left
  auto side = RenderPoints({Flat(p, c)}, {.width = 100, .view = RenderView::kSide});  // y right, z up
  ASSERT_TRUE(side.ok());
  EXPECT_EQ(Pixel(*side, 8, side->height - 9), (Rgb{3, 3, 3}));  // shares (y, z) = (0, 0) with point 0, drawn later
  auto iso = RenderPoints({Flat(p, c)}, {.width = 100, .view = RenderView::kIso});
  ASSERT_TRUE(iso.ok());
  EXPECT_EQ(Count(*iso, kWhite), static_cast<std::size_t>(100 * iso->height - 3));  // three distinct pixels
}

TEST(RenderPointsTest, TheNearerPointWinsWhateverTheDrawingOrder) {
  // Front view looks along +y: smaller y is nearer. Without normals, depth shades the colour:
  // the nearest point keeps it, the farthest gets 45 %.
  RenderLayer l = Layer({{0, 3, 0}, {0, -1, 0}, {1, 0, 1}}, {{200, 100, 0}, {0, 100, 200}, {0, 0, 0}});
  auto img = RenderPoints({l}, {.width = 100});
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(Pixel(*img, 8, img->height - 9), (Rgb{0, 100, 200}));
  std::swap(l.positions[0], l.positions[1]);
  std::swap(l.colors[0], l.colors[1]);
  img = RenderPoints({l}, {.width = 100});
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(Pixel(*img, 8, img->height - 9), (Rgb{0, 100, 200}));
  // Alone, the far point is drawn darker.
  RenderLayer far = Layer({{0, 3, 0}, {0, -1, 0}, {1, 0, 1}}, {{200, 100, 0}, {0, 0, 0}, {0, 0, 0}});
  far.positions[1] = {0.5f, -1, 0.5f};  // out of the way
  img = RenderPoints({far}, {.width = 100});
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(Pixel(*img, 8, img->height - 9), (Rgb{90, 45, 0}));
}

TEST(RenderPointsTest, AnOnTopLayerCoversNearerPointsOfEarlierLayers) {
  const RenderLayer scan = Layer({{0, -5, 0}, {1, 0, 1}}, {{10, 10, 10}});
  const RenderLayer lines = Flat({{0, 5, 0}}, {{255, 0, 0}});
  auto img = RenderPoints({scan, lines}, {.width = 64});
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(Pixel(*img, 8, img->height - 9), (Rgb{255, 0, 0}));
  RenderLayer behind = lines;
  behind.on_top = false;
  img = RenderPoints({scan, behind}, {.width = 64});
  ASSERT_TRUE(img.ok());
  EXPECT_NE(Pixel(*img, 8, img->height - 9), (Rgb{255, 0, 0}));
}

TEST(RenderPointsTest, SplatsAreDiscsOfTheLayersRadius) {
  RenderLayer l = Flat({{0, 0, 0}, {1, 0, 1}}, {{0, 0, 255}});
  l.splat_radius_px = 2;
  auto img = RenderPoints({l}, {.width = 100});
  ASSERT_TRUE(img.ok());
  // The disc dx^2 + dy^2 <= 4 has 13 pixels; at the corner points the margin keeps all of them.
  EXPECT_EQ(Count(*img, (Rgb{0, 0, 255})), 2u * 13u);
}

TEST(RenderPointsTest, ColoursDefaultToGreyAndOneColourServesAllPoints) {
  auto grey = RenderPoints({Flat({{0, 0, 0}, {1, 0, 1}}, {})}, {.width = 32});
  ASSERT_TRUE(grey.ok());
  EXPECT_EQ(Count(*grey, (Rgb{60, 60, 60})), 2u);
  auto one = RenderPoints({Flat({{0, 0, 0}, {1, 0, 1}, {0.5f, 0, 0.5f}}, {{7, 8, 9}})}, {.width = 32});
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(Count(*one, (Rgb{7, 8, 9})), 3u);
}

TEST(RenderPointsTest, NormalsShadeByTheirAngleToTheLight) {
  RenderLayer facing = Layer({{0, 0, 0}, {1, 0, 1}}, {{200, 200, 200}});
  facing.normals.assign(2, Eigen::Vector3f(0, -1, 0));  // toward the viewer
  RenderLayer edge_on = facing;
  edge_on.normals.assign(2, Eigen::Vector3f(1, 0, -1).normalized());
  auto a = RenderPoints({facing}, {.width = 32});
  auto b = RenderPoints({edge_on}, {.width = 32});
  ASSERT_TRUE(a.ok() && b.ok());
  const Rgb lit = Pixel(*a, 8, a->height - 9), dim = Pixel(*b, 8, b->height - 9);
  EXPECT_GT(lit[0], dim[0]);
  EXPECT_GE(dim[0], static_cast<std::uint8_t>(0.35 * 200));  // ambient floor
  EXPECT_LE(lit[0], 200);
}

TEST(RenderPointsTest, NonFinitePointsAreSkipped) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  auto with = RenderPoints({Flat({{0, 0, 0}, {nan, 0, 0}, {1, 0, 0.5f}, {0, inf, 100}}, {{255, 0, 0}})}, {.width = 200});
  auto without = RenderPoints({Flat({{0, 0, 0}, {1, 0, 0.5f}}, {{255, 0, 0}})}, {.width = 200});
  ASSERT_TRUE(with.ok() && without.ok());
  EXPECT_EQ(with->height, without->height);
  EXPECT_EQ(with->rgb, without->rgb);
}

TEST(RenderPointsTest, NothingToRenderIsAnError) {
  for (const std::vector<RenderLayer>& layers :
       {std::vector<RenderLayer>{}, std::vector<RenderLayer>{RenderLayer{}},
        std::vector<RenderLayer>{Flat({{std::numeric_limits<float>::quiet_NaN(), 0, 0}}, {})}}) {
    const Status s = RenderPoints(layers, {}).status();
    EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
    EXPECT_EQ(s.message(), "RenderPoints: nothing to render");
  }
}

TEST(RenderPointsTest, TheWidthIsChecked) {
  EXPECT_TRUE(RenderOptions{.width = 16}.Validate().ok());
  EXPECT_TRUE(RenderOptions{.width = 16384}.Validate().ok());
  for (const int w : {15, 0, -5, 16385}) {
    const Status s = RenderPoints({Flat({{0, 0, 0}}, {})}, {.width = w}).status();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << w;
    EXPECT_EQ(s.message(), "RenderOptions.width must be in [16, 16384]") << w;
  }
}

TEST(RenderPointsTest, AWallSeenEdgeOnStaysInsideTheImage) {
  // A wall in the plane x = 0 seen from the front projects onto a vertical line.
  std::vector<Eigen::Vector3f> wall;
  for (int y = 0; y <= 10; ++y)
    for (int z = 0; z <= 10; ++z) wall.emplace_back(0.0f, 0.1f * y, 0.1f * z);
  auto img = RenderPoints({Flat(wall, {{0, 0, 0}})}, {.width = 64});
  ASSERT_TRUE(img.ok()) << img.status().ToString();
  EXPECT_EQ(img->width, 64);
  // All eleven heights appear as separate pixels, bottom and top included.
  EXPECT_EQ(Count(*img, (Rgb{0, 0, 0})), 11u);
}

TEST(RenderPointsTest, LabelColoursAreDistinctAndGreyIsForNoLabel) {
  EXPECT_EQ(LabelColor(-1), (Rgb{150, 150, 150}));
  EXPECT_EQ(LabelColor(-7), (Rgb{150, 150, 150}));
  std::set<Rgb> seen;
  for (long long i = 0; i < 50; ++i) {
    const Rgb c = LabelColor(i);
    EXPECT_EQ(c, LabelColor(i));
    EXPECT_NE(c, LabelColor(-1)) << i;
    const int hi = std::max({c[0], c[1], c[2]}), lo = std::min({c[0], c[1], c[2]});
    EXPECT_EQ(hi, 242) << i;  // value 0.95
    EXPECT_EQ(lo, 36) << i;   // saturation 0.85
    seen.insert(c);
  }
  EXPECT_EQ(seen.size(), 50u);
}

}  // namespace
}  // namespace symscan

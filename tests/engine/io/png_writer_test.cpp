#include "engine/io/png_writer.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <filesystem>
#include <tuple>

#include "tests/support/test_files.h"

namespace symscan {
namespace {

struct PngChunk {
  std::string type, data;
  bool crc_ok = false;
};

std::uint32_t Get32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
  return v;
}

// The chunks after the signature; empty when the file is cut short.
std::vector<PngChunk> Chunks(const std::string& png) {
  std::vector<PngChunk> out;
  std::size_t at = 8;
  while (at + 12 <= png.size()) {
    const std::uint32_t len = Get32(png, at);
    if (at + 12 + len > png.size()) return {};
    PngChunk c{png.substr(at + 4, 4), png.substr(at + 8, len)};
    const std::string td = png.substr(at + 4, 4 + len);
    c.crc_ok = Get32(png, at + 8 + len) == crc32(0, reinterpret_cast<const Bytef*>(td.data()), static_cast<uInt>(td.size()));
    out.push_back(std::move(c));
    at += 12 + len;
  }
  return at == png.size() ? out : std::vector<PngChunk>{};
}

TEST(PngWriterTest, ChunksHeaderAndPixelsDecodeBack) {
  testing::TempDir dir;
  const int w = 3, h = 2;
  std::vector<std::uint8_t> rgb(w * h * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(17 * i + 5);
  ASSERT_TRUE(WritePng(dir.File("a.png"), w, h, rgb).ok());
  const std::string png = testing::ReadFile(dir.File("a.png"));
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::vector<PngChunk> chunks = Chunks(png);
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[0].type, "IHDR");
  EXPECT_EQ(chunks[1].type, "IDAT");
  EXPECT_EQ(chunks[2].type, "IEND");
  for (const PngChunk& c : chunks) EXPECT_TRUE(c.crc_ok) << c.type;
  ASSERT_EQ(chunks[0].data.size(), 13u);
  EXPECT_EQ(Get32(chunks[0].data, 0), 3u);  // width
  EXPECT_EQ(Get32(chunks[0].data, 4), 2u);  // height
  EXPECT_EQ(chunks[0].data.substr(8), std::string("\x08\x02\x00\x00\x00", 5));  // 8-bit RGB, deflate, no filter, no interlace
  EXPECT_TRUE(chunks[2].data.empty());
  // Each row is a filter byte (0: none) and the row's pixels, top row first.
  std::string raw(h * (1 + w * 3) + 16, '\0');
  uLongf raw_len = raw.size();
  ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_len, reinterpret_cast<const Bytef*>(chunks[1].data.data()),
                       chunks[1].data.size()),
            Z_OK);
  ASSERT_EQ(raw_len, static_cast<uLongf>(h * (1 + w * 3)));
  for (int y = 0; y < h; ++y) {
    EXPECT_EQ(raw[y * (1 + w * 3)], 0) << y;
    for (int k = 0; k < w * 3; ++k)
      EXPECT_EQ(static_cast<std::uint8_t>(raw[y * (1 + w * 3) + 1 + k]), rgb[y * w * 3 + k]) << y << " " << k;
  }
}

TEST(PngWriterTest, ALargeImageStaysSmallWhenUniform) {
  testing::TempDir dir;
  const int w = 1024, h = 768;
  ASSERT_TRUE(WritePng(dir.File("white.png"), w, h, std::vector<std::uint8_t>(w * h * 3, 255)).ok());
  const std::string png = testing::ReadFile(dir.File("white.png"));
  const std::vector<PngChunk> chunks = Chunks(png);
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(Get32(chunks[0].data, 0), 1024u);
  EXPECT_EQ(Get32(chunks[0].data, 4), 768u);
  EXPECT_LT(png.size(), 20000u);  // compressed, not the 2.3 MB of raw pixels
}

TEST(PngWriterTest, ASizeThatDoesNotMatchTheBufferIsRefused) {
  testing::TempDir dir;
  const std::string path = dir.File("bad.png");
  for (const auto& [w, h, bytes] : std::vector<std::tuple<int, int, std::size_t>>{{2, 2, 11}, {2, 2, 13}, {0, 4, 0}, {4, 0, 0}, {-1, -3, 9}}) {
    const Status s = WritePng(path, w, h, std::vector<std::uint8_t>(bytes, 0));
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << w << "x" << h << " " << bytes;
    EXPECT_NE(s.message().find("WritePng: image size does not match the pixel buffer"), std::string::npos) << s.message();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(PngWriterTest, AnUnwritablePathFailsNamingTheWriter) {
  testing::TempDir dir;
  const std::string path = dir.File("missing/a.png");
  const Status s = WritePng(path, 1, 1, {1, 2, 3});
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_NE(s.message().find("WritePng: cannot create " + path + ".tmp"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace symscan

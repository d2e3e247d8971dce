// LzfDecompress: hand-made streams with known output, round trips of liblzf's own compressor
// (the one PCL's binary_compressed writer uses) over float columns and text, and corrupt
// streams, which must be DATA_LOSS and never read or write out of bounds.
#include "engine/io/lzf_decompress.h"

#include <lzf.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace symscan {
namespace {

std::string Compress(const std::string& raw) {
  std::string out(raw.size() + raw.size() / 16 + 64, '\0');
  const unsigned n = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), out.data(), static_cast<unsigned>(out.size()));
  out.resize(n);
  return out;
}

std::string AsString(const std::vector<char>& v) { return std::string(v.begin(), v.end()); }

TEST(LzfDecompressTest, BackReferencesDecode) {
  // "abcabcabc": literal "abc" then a back reference of length 6 at distance 3.
  std::string in;
  in.push_back(2);
  in += "abc";
  in.push_back(static_cast<char>((4 << 5) | 0));  // len field 4 -> 6 bytes, offset high 0
  in.push_back(2);                                   // offset low: distance 3
  auto r = LzfDecompress(in, 9);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(AsString(*r), "abcabcabc");
  EXPECT_EQ(LzfDecompress(in, 10).status().code(), StatusCode::kDataLoss);  // promised more than it holds
  EXPECT_EQ(LzfDecompress(in, 8).status().code(), StatusCode::kDataLoss);   // holds more than promised
}

TEST(LzfDecompressTest, LongBackReferenceUsesTheExtraLengthByte) {
  // 'x', then a reference of 7 + 200 + 2 = 209 bytes at distance 1 (a run).
  std::string in = {0, 'x', static_cast<char>(7 << 5), static_cast<char>(200), 0};
  auto r = LzfDecompress(in, 210);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(AsString(*r), std::string(210, 'x'));
}

TEST(LzfDecompressTest, RoundTripsOfLiblzfCompressedData) {
  std::mt19937 rng(7);
  std::vector<std::string> inputs = {"", "a", std::string(100000, 'z')};
  // Column-major float32 like a PCD binary_compressed body: smooth coordinates, then noise.
  std::string columns;
  for (int i = 0; i < 50000; ++i) {
    const float v = 0.001f * static_cast<float>(i) + 0.0001f * std::sin(static_cast<float>(i));
    columns.append(reinterpret_cast<const char*>(&v), 4);
  }
  std::normal_distribution<float> noise(0.0f, 1.0f);
  for (int i = 0; i < 50000; ++i) {
    const float v = noise(rng);
    columns.append(reinterpret_cast<const char*>(&v), 4);
  }
  inputs.push_back(columns);
  std::string text;
  for (int i = 0; i < 20000; ++i) text += "vertex " + std::to_string(i % 97) + " ";
  inputs.push_back(text);
  for (const std::string& raw : inputs) {
    const std::string z = Compress(raw);
    ASSERT_TRUE(raw.empty() || !z.empty()) << raw.size();
    auto r = LzfDecompress(z, raw.size());
    ASSERT_TRUE(r.ok()) << raw.size() << ": " << r.status().ToString();
    EXPECT_EQ(AsString(*r), raw) << raw.size();
  }
}

TEST(LzfDecompressTest, CorruptStreamsAreDataLoss) {
  const std::string raw = std::string(3000, 'q') + "some text to keep literal runs in the stream" + std::string(3000, 'r');
  const std::string z = Compress(raw);
  // Every truncation fails cleanly.
  for (std::size_t n = 0; n < z.size(); ++n) {
    auto r = LzfDecompress(std::string_view(z).substr(0, n), raw.size());
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << "truncated to " << n;
  }
  // A reference before the output start, a literal run past the input end, a reference
  // past the output end.
  const std::string before_start = {static_cast<char>(0x20), 0};
  const std::string literal_past_end = {31, 'a', 'b'};
  const std::string past_output = {0, 'a', static_cast<char>(0x20), 0};
  EXPECT_EQ(LzfDecompress(before_start, 3).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(LzfDecompress(literal_past_end, 32).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(LzfDecompress(past_output, 2).status().code(), StatusCode::kDataLoss);
  // Flipped bytes: an error or some output of the promised size, never a crash.
  std::mt19937 rng(3);
  for (int k = 0; k < 2000; ++k) {
    std::string bad = z;
    bad[rng() % bad.size()] = static_cast<char>(rng());
    auto r = LzfDecompress(bad, raw.size());
    if (r.ok()) EXPECT_EQ(r->size(), raw.size());
    else EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  }
}

}  // namespace
}  // namespace symscan

// Sha256Hex, Sha256File and the streaming Sha256Hasher against the FIPS 180-2 test vectors.
#include "server/uploads/sha256.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/support/test_files.h"

namespace symscan::server {
namespace {

struct Vector {
  std::string message;
  const char* digest;
};

const Vector kVectors[] = {
    {"", "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"},
    {"abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"},
    {"abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu",
     "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1"},
    {"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq",
     "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"},
    {std::string(1'000'000, 'a'), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"},
};

TEST(Sha256Test, KnownVectors) {
  for (const Vector& v : kVectors) {
    auto d = Sha256Hex(v.message);
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    EXPECT_EQ(*d, v.digest) << v.message.substr(0, 20);
  }
}

TEST(Sha256Test, StreamingInPiecesMatchesOneShot) {
  for (const Vector& v : kVectors) {
    for (std::size_t piece : {std::size_t{1}, std::size_t{63}, std::size_t{64}, std::size_t{65}, std::size_t{4097}}) {
      Sha256Hasher h;
      for (std::size_t at = 0; at < v.message.size(); at += piece)
        ASSERT_TRUE(h.Update(std::string_view(v.message).substr(at, piece)).ok());
      EXPECT_EQ(*h.HexDigest(), v.digest) << "piece " << piece;
      if (v.message.size() > 100'000) break;  // the million a's once, in 1-byte pieces
    }
  }
}

TEST(Sha256Test, DigestSoFarLetsTheHasherContinue) {
  Sha256Hasher h;
  ASSERT_TRUE(h.Update("a").ok());
  EXPECT_EQ(*h.HexDigest(), *Sha256Hex("a"));
  ASSERT_TRUE(h.Update("bc").ok());
  EXPECT_EQ(*h.HexDigest(), kVectors[1].digest);
  EXPECT_EQ(*h.HexDigest(), kVectors[1].digest);  // asking twice changes nothing
  ASSERT_TRUE(h.Reset().ok());
  EXPECT_EQ(*h.HexDigest(), kVectors[0].digest);
}

TEST(Sha256Test, FilesWholeAndByPrefix) {
  testing::TempDir dir;
  const std::string& million = kVectors[4].message;
  testing::WriteFile(dir.File("a.bin"), million + "tail");
  // More than one 1 MiB read block.
  auto whole = Sha256File(dir.File("a.bin"));
  ASSERT_TRUE(whole.ok()) << whole.status().ToString();
  EXPECT_EQ(*whole, *Sha256Hex(million + "tail"));

  Sha256Hasher h;
  ASSERT_TRUE(h.UpdateFromFile(dir.File("a.bin"), million.size()).ok());
  EXPECT_EQ(*h.HexDigest(), kVectors[4].digest);
  ASSERT_TRUE(h.Update("tail").ok());
  EXPECT_EQ(*h.HexDigest(), *whole);

  Sha256Hasher short_file;
  EXPECT_EQ(short_file.UpdateFromFile(dir.File("a.bin"), million.size() + 5).code(), StatusCode::kDataLoss);
  EXPECT_EQ(short_file.UpdateFromFile(dir.File("missing.bin"), 1).code(), StatusCode::kNotFound);
  EXPECT_EQ(Sha256File(dir.File("missing.bin")).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace symscan::server

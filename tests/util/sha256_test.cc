// SHA-256 against the FIPS 180-4 / NIST example vectors and the padding's block boundaries.
#include "util/sha256.h"

#include <gtest/gtest.h>

#include <string>

namespace facetlab {
namespace {

// NIST "SHA256.pdf" examples (csrc.nist.gov, Cryptographic Standards and Guidelines).
TEST(Sha256, NistExampleVectors) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // 56 bytes: the length no longer fits in the first block, so padding adds a second one.
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

// One million 'a' (FIPS 180-4's long example): 15625 whole blocks, then a padding block.
TEST(Sha256, MillionAs) {
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Bytes above 0x7f are hashed as unsigned: sha256 of the single byte 0xff.
TEST(Sha256, HighBytes) {
  EXPECT_EQ(sha256_hex(std::string(1, '\xff')),
            "a8100ae6aa1940d0b663bb31cd466142ebbdbd5187131b92d93818987832eb89");
}

}  // namespace
}  // namespace facetlab

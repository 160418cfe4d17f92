#include "vtb/core/excerpt.hpp"

#include <gtest/gtest.h>

#include <string>

namespace vtb {
namespace {

TEST(Excerpt, QuotesShortTextAsIs) { EXPECT_EQ(quote_excerpt("seed"), "'seed'"); }

TEST(Excerpt, EscapesControlBytesQuotesAndInvalidUtf8) {
  EXPECT_EQ(quote_excerpt("a\nb\tc\x1b[2J'\\\xe9"), "'a\\nb\\tc\\x1b[2J\\'\\\\\\xe9'");
  EXPECT_EQ(escape_excerpt(std::string("\0x", 2)), "\\x00x");
}

TEST(Excerpt, KeepsValidUtf8) { EXPECT_EQ(quote_excerpt("caf\xc3\xa9 \xe2\x86\x92"), "'caf\xc3\xa9 \xe2\x86\x92'"); }

TEST(Excerpt, CutsLongTextAndSaysHowLongItWas) {
  const std::string token(5'000'000, 'x');
  const std::string q = quote_excerpt(token, 20);
  EXPECT_EQ(q, "'" + std::string(20, 'x') + "'… (5000000 bytes)");
  // Never cuts inside a character: 19 'a' then a two-byte é that would end at byte 21.
  const std::string s = std::string(19, 'a') + "\xc3\xa9zzz";
  EXPECT_EQ(escape_excerpt(s, 20), std::string(19, 'a') + "… (24 bytes)");
}

TEST(Excerpt, RecognisesUtf8) {
  EXPECT_TRUE(is_valid_utf8("plain"));
  EXPECT_TRUE(is_valid_utf8("caf\xc3\xa9"));
  EXPECT_FALSE(is_valid_utf8("caf\xe9"));
  EXPECT_FALSE(is_valid_utf8("\xc0\xaf"));          // overlong '/'
  EXPECT_FALSE(is_valid_utf8("\xed\xa0\x80"));      // a surrogate
  EXPECT_FALSE(is_valid_utf8("\xf4\x90\x80\x80"));  // above U+10FFFF
  EXPECT_FALSE(is_valid_utf8("\xe2\x86"));          // cut short
}

}  // namespace
}  // namespace vtb

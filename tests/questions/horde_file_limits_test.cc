// The limits of a horde file's text (docs/horde-file.md, "Limits"): integers
// a double cannot hold, and the length of names and formulas. Every message
// names the file, line and key, and quotes at most about 200 bytes.
#include <gtest/gtest.h>

#include <string>

#include "horde/questions/horde_file.h"

namespace horde {
namespace {

std::string Horde(const std::string& demon_name = "d", const std::string& extra = "",
                  const std::string& cumulant = "1", const std::string& gamma = "0.9") {
  return "[actions]\nnames = [\"a\", \"b\"]\n\n[[signal]]\nname = \"x\"\n\n"
         "[[feature_set]]\nname = \"f\"\n  [[feature_set.component]]\n  type = \"bias\"\n\n"
         "[[policy]]\nname = \"pa\"\naction = \"a\"\n\n[behaviour]\npolicy = \"pa\"\n\n" +
         extra + "[[demon]]\nname = \"" + demon_name +
         "\"\npolicy = \"pa\"\nfeatures = \"f\"\ncumulant = " + cumulant + "\ngamma = " + gamma +
         "\nlearner = { algorithm = \"td\", alpha = 0.1 }\n";
}

std::string Error(const std::string& text) {
  const Result<HordeSpec> r = parse_horde_file(text, "t.toml");
  return r.ok() ? "" : r.status().message();
}

TEST(HordeFileLimits, TheFileLoads) { EXPECT_EQ(Error(Horde()), ""); }

TEST(HordeFileLimits, AnIntegerCumulantADoubleCannotHoldIsRefusedAsWritten) {
  // toml++ reads it as an int64; as a double it was read as 0.
  EXPECT_EQ(Error(Horde("d", "", "123456789012345678")),
            "t.toml:23:12: demon \"d\": cumulant: the integer 123456789012345678 is beyond "
            "2^53 = 9007199254740992 in magnitude: a double cannot hold it exactly (write "
            "1.2345678901234568e+17 if that is meant)");
  // In a string, the same.
  EXPECT_NE(Error(Horde("d", "", "\"123456789012345678\"")).find("the integer 123456789012345678"),
            std::string::npos);
  // 2^53 is exact.
  const Result<HordeSpec> r = parse_horde_file(Horde("d", "", "9007199254740992"), "t.toml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().demons[0].cumulant.value, 9007199254740992.0);
}

TEST(HordeFileLimits, AHugeIntegerGammaIsRefusedNotReadAsZero) {
  const std::string m = Error(Horde("d", "", "1", "0x7FFFFFFFFFFFFFFF"));
  EXPECT_NE(m.find("t.toml:24:9: demon \"d\": gamma: the integer 0x7FFFFFFFFFFFFFFF is beyond"),
            std::string::npos)
      << m;
  EXPECT_EQ(m.find(" 0,"), std::string::npos) << m;
}

TEST(HordeFileLimits, ANumberKeyIsRefusedTheSameWay) {
  const std::string m = Error("[clock]\nstep = 123456789012345678\n" + Horde());
  EXPECT_TRUE(m.starts_with("t.toml:2:8: [clock]: step: the integer 123456789012345678 is beyond"))
      << m;
}

TEST(HordeFileLimits, NamesAreAtMost200Bytes) {
  EXPECT_EQ(Error(Horde(std::string(200, 'n'))), "");
  const std::string m = Error(Horde(std::string(201, 'n')));
  EXPECT_NE(m.find("the name is 201 bytes long; a name is at most 200"), std::string::npos) << m;
}

TEST(HordeFileLimits, ATenMegabyteNameIsRefusedQuicklyWithAShortMessage) {
  // (How quickly is measured, not asserted here: docs/robustness.md. Before
  // the limit, the "did you mean" of the last one took 5 s.)
  for (const std::string& text :
       {Horde(std::string(10'000'000, 'n')),
        Horde("d", "[[policy]]\nname = \"" + std::string(10'000'000, 'p') + "\"\naction = \"a\"\n"),
        Horde("d", "[[feature_set]]\nname = \"" + std::string(10'000'000, 'f') + "\"\n"),
        "[actions]\nnames = [\"" + std::string(10'000'000, 'a') + "\"]\n",
        "[actions]\n" + std::string(1'000'000, 'k') + " = 1\n"}) {
    const std::string m = Error(text);
    EXPECT_FALSE(m.empty());
    EXPECT_LT(m.size(), 500u) << m.substr(0, 500);
    EXPECT_NE(m.find("more bytes)"), std::string::npos) << m.substr(0, 500);
  }
}

TEST(HordeFileLimits, FormulasAreAtMost10000Bytes) {
  std::string f = "x";
  while (f.size() + 4 <= 10'000) f += " + x";
  EXPECT_EQ(Error(Horde("d", "", "\"" + f + "\"")), "");
  const std::string m = Error(Horde("d", "", "\"" + f + " + x + x\""));
  EXPECT_NE(m.find("demon \"d\": cumulant: the formula is 10005 bytes long; a formula is at most "
                   "10000"),
            std::string::npos)
      << m.substr(0, 300);
  EXPECT_LT(m.size(), 400u);
}

TEST(HordeFileLimits, AGeneratorValueADoubleCannotHoldIsRefused) {
  const std::string m =
      Error(Horde() +
            "\n[[generate]]\neach = { g = [0.5, 123456789012345678] }\n"
            "[generate.demon]\nname = \"g{g}\"\npolicy = \"pa\"\nfeatures = \"f\"\n"
            "cumulant = 1\ngamma = \"{g}\"\nlearner = { algorithm = \"td\", alpha = 0.1 }\n");
  EXPECT_NE(m.find("generator: each.g: the integer 123456789012345678 is beyond"),
            std::string::npos)
      << m;
}

}  // namespace
}  // namespace horde

// summary.json: insertion order, escaping, round-trip number formatting and the flat parser.
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "src/core/errors.h"
#include "src/io/summary_json.h"

namespace shearcell::io {
namespace {

class JsonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    directory_ = std::filesystem::temp_directory_path() /
                 ("shearcell_test_json_" + std::to_string(::getpid()) + "_" + test->name());
    std::filesystem::remove_all(directory_);
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }
  std::filesystem::path temp_path(const std::string& name) const { return directory_ / name; }

  std::filesystem::path directory_;
};

TEST_F(JsonTest, FormatEscapesStrings) {
  EXPECT_EQ(json_quoted("plain"), "\"plain\"");
  EXPECT_EQ(json_quoted("say \"hi\"\\"), "\"say \\\"hi\\\"\\\\\"");
  EXPECT_EQ(json_quoted("a\nb\tc\rd\be\ff"), "\"a\\nb\\tc\\rd\\be\\ff\"");
  EXPECT_EQ(json_quoted(std::string("\x01\x1f", 2)), "\"\\u0001\\u001f\"");
  // UTF-8 passes through; DEL is escaped (valid JSON, and required of the TOML strings that share
  // this quoting).
  EXPECT_EQ(json_quoted("\xce\xb3 / \x7f"), "\"\xce\xb3 / \\u007f\"");
}

TEST_F(JsonTest, FormatNumbersRoundTripAndNonFiniteBecomesNull) {
  EXPECT_EQ(json_number(0.1), "0.1");
  EXPECT_EQ(json_number(2.0), "2");
  EXPECT_EQ(json_number(-0.0), "-0");
  EXPECT_EQ(json_number(1e308), "1e+308");
  EXPECT_EQ(json_number(5e-324), "5e-324");
  EXPECT_EQ(json_number(std::numeric_limits<double>::quiet_NaN()), "null");
  EXPECT_EQ(json_number(std::numeric_limits<double>::infinity()), "null");
  EXPECT_EQ(json_number(-std::numeric_limits<double>::infinity()), "null");
  for (double value : {1.0 / 3.0, std::nextafter(1.0, 2.0), 6.02214076e23, -1.2345678901234567e-7,
                       std::numeric_limits<double>::max(), std::numeric_limits<double>::min()}) {
    const std::string text = json_number(value);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(std::strtod(text.c_str(), nullptr)),
              std::bit_cast<std::uint64_t>(value))
        << text;
  }
}

TEST_F(JsonTest, SummaryKeepsInsertionOrderAndReplacesInPlace) {
  SummaryJson summary;
  summary.set("grains", std::int64_t{400});
  summary.set("effective_friction", 0.35);
  summary.set("version", std::string("0.1.0"));
  summary.set("converged", true);
  summary.set("threads", 2);       // int: stored as an integer
  summary.set("name", "literal");  // a literal: stored as a string, not a bool
  summary.set("diffusivity", std::nan(""));
  summary.set("effective_friction", 0.375);  // replaced, keeps its place
  EXPECT_EQ(summary.to_string(),
            "{\n"
            "  \"grains\": 400,\n"
            "  \"effective_friction\": 0.375,\n"
            "  \"version\": \"0.1.0\",\n"
            "  \"converged\": true,\n"
            "  \"threads\": 2,\n"
            "  \"name\": \"literal\",\n"
            "  \"diffusivity\": null\n"
            "}\n");
  EXPECT_TRUE(summary.contains("threads"));
  EXPECT_FALSE(summary.contains("missing"));
  EXPECT_EQ(SummaryJson().to_string(), "{}\n");
}

TEST_F(JsonTest, SummaryWholeDoublesKeepTheirTypeThroughTheText) {
  SummaryJson summary;
  summary.set("cell_height", 20.0);
  summary.set("steps", std::int64_t{20});
  const std::string text = summary.to_string();
  EXPECT_EQ(text, "{\n  \"cell_height\": 20.0,\n  \"steps\": 20\n}\n");
  const SummaryJson read = SummaryJson::parse(text, "text");
  EXPECT_EQ(std::get<double>(*read.find("cell_height")), 20.0);
  EXPECT_EQ(std::get<std::int64_t>(*read.find("steps")), 20);
}

TEST_F(JsonTest, SummaryWritesBytesThatAreNotUtf8AsReplacementCharacters) {
  SummaryJson summary;
  summary.set("label", std::string("a\xff"
                                   "b"));
  EXPECT_EQ(summary.to_string(),
            "{\n  \"label\": \"a\xef\xbf\xbd"
            "b\"\n}\n");
}

TEST_F(JsonTest, WritesAtomicallyAndReadsNumbersBack) {
  SummaryJson summary;
  summary.set("inertial_number", 0.1);
  summary.set("strain_measured", 25.000000000000004);
  summary.set("steps", std::int64_t{9007199254740993});
  summary.set("label", std::string("quote \" and \\ backslash"));
  summary.set("ok", false);
  summary.set("vortex_size_err", std::numeric_limits<double>::infinity());
  const std::filesystem::path path = temp_path("summary.json");
  summary.write_atomically(path);
  EXPECT_FALSE(std::filesystem::exists(temp_path("summary.json.tmp")));

  const std::map<std::string, double> numbers = SummaryJson::read_numbers(path);
  EXPECT_EQ(numbers.at("inertial_number"), 0.1);
  EXPECT_EQ(numbers.at("strain_measured"), 25.000000000000004);
  EXPECT_EQ(numbers.at("ok"), 0.0);
  EXPECT_TRUE(std::isnan(numbers.at("vortex_size_err")));
  EXPECT_FALSE(numbers.contains("label"));

  const SummaryJson read = SummaryJson::read(path);
  EXPECT_EQ(std::get<std::int64_t>(*read.find("steps")), 9007199254740993);  // not via double
  EXPECT_EQ(std::get<std::string>(*read.find("label")), "quote \" and \\ backslash");
  EXPECT_EQ(read.entries().front().first, "inertial_number");
  EXPECT_EQ(read.to_string(), summary.to_string());
}

TEST_F(JsonTest, SummaryParseAcceptsJsonEscapesAndWhitespace) {
  const SummaryJson parsed = SummaryJson::parse(
      " {\"a\\u00e9\" : \"\\ud83d\\ude00\\/\\n\", \"n\":-1.5E+2,\"z\":0, \"e\": 1e-5 } \n", "text");
  EXPECT_EQ(std::get<std::string>(*parsed.find("a\xc3\xa9")), "\xf0\x9f\x98\x80/\n");
  EXPECT_EQ(std::get<double>(*parsed.find("n")), -150.0);
  EXPECT_EQ(std::get<std::int64_t>(*parsed.find("z")), 0);
  EXPECT_EQ(std::get<double>(*parsed.find("e")), 1e-5);
  EXPECT_TRUE(SummaryJson::parse("{}", "text").entries().empty());
}

TEST_F(JsonTest, SummaryParseIntegersBeyondInt64BecomeDoubles) {
  const SummaryJson parsed = SummaryJson::parse(
      "{\"max\": 9223372036854775807, \"min\": -9223372036854775808,"
      " \"big\": 9223372036854775808}",
      "text");
  EXPECT_EQ(std::get<std::int64_t>(*parsed.find("max")), std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(std::get<std::int64_t>(*parsed.find("min")), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(std::get<double>(*parsed.find("big")), 9223372036854775808.0);
}

TEST_F(JsonTest, SummaryParseARepeatedKeyKeepsItsFirstPlaceAndItsLastValue) {
  const SummaryJson parsed = SummaryJson::parse("{\"a\": 1, \"b\": 2, \"a\": 3}", "text");
  ASSERT_EQ(parsed.entries().size(), 2u);
  EXPECT_EQ(parsed.entries()[0].first, "a");
  EXPECT_EQ(std::get<std::int64_t>(parsed.entries()[0].second), 3);
  EXPECT_EQ(parsed.entries()[1].first, "b");
}

TEST_F(JsonTest, SummaryParseRefusesWhatIsNotAFlatObjectWithClearMessages) {
  const auto message_of = [](std::string_view text) {
    try {
      SummaryJson::parse(text, "summary.json");
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message_of("{\"a\": {\"b\": 1}}").find("nested"), std::string::npos);
  EXPECT_NE(message_of("{\"a\": [1]}").find("nested"), std::string::npos);
  EXPECT_NE(message_of("{\n\"a\": 1,\n\"b\" 2}").find("line 3"), std::string::npos);
  EXPECT_NE(message_of("{\"a\": 01}").find("summary.json"), std::string::npos);
  EXPECT_NE(message_of("{\"a\": 1} x").find("expected end of input"), std::string::npos);
  EXPECT_NE(message_of("{\"a\": \"open").find("missing closing quote"), std::string::npos);
  EXPECT_NE(message_of("[1, 2]").find("expected a JSON object"), std::string::npos);
  EXPECT_NE(message_of("{\"a\": 1.}").find("expected digit after '.'"), std::string::npos);
  EXPECT_NE(message_of("{\"a\": +1}").find("invalid literal"), std::string::npos);
  EXPECT_NE(message_of("{\"a\": 1e999}").find("number overflow"), std::string::npos);
  EXPECT_NE(message_of("").find("unexpected end of input"), std::string::npos);
}

TEST_F(JsonTest, AListOfStringsRoundTripsAndIsSkippedByReadNumbers) {
  SummaryJson summary;
  summary.set("grains", 402);
  summary.set("warnings", std::vector<std::string>{"steady state not detected", "a \"quote\""});
  summary.set("empty", std::vector<std::string>{});
  const SummaryJson parsed = SummaryJson::parse(summary.to_string(), "text");
  ASSERT_EQ(parsed.entries().size(), 3u);
  EXPECT_EQ(std::get<std::vector<std::string>>(*parsed.find("warnings")),
            (std::vector<std::string>{"steady state not detected", "a \"quote\""}));
  EXPECT_TRUE(std::get<std::vector<std::string>>(*parsed.find("empty")).empty());
  const auto path = temp_path("list.json");
  summary.write_atomically(path);
  const auto numbers = SummaryJson::read_numbers(path);
  EXPECT_EQ(numbers.size(), 1u);
  EXPECT_EQ(numbers.at("grains"), 402.0);
}

TEST_F(JsonTest, ReadingAMissingFileIsAnInputError) {
  try {
    SummaryJson::read_numbers(temp_path("absent.json"));
    ADD_FAILURE();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("absent.json"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("no such file"), std::string::npos);
  }
}

}  // namespace
}  // namespace shearcell::io

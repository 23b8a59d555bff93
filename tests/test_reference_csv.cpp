// The reference-path CSV loader: accepted forms and every malformed variant named with its
// file, line, column and what was expected.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "dobibs/io/reference_csv.hpp"

using namespace dobibs;

namespace {

std::string error_of(const std::string& text) {
  try {
    parse_reference_csv(text, "path.csv");
  } catch (const ReferenceCsvError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ReferenceCsv, AcceptsPositionsYawAndDerivatives) {
  const SampledPath a = parse_reference_csv(
      "# a comment\n t , x, y, z\n0, 0, 0, -1\n\n0.5, 1, 2, -1.5\r\n1.0, 2, 4, -2\n", "a.csv");
  ASSERT_EQ(a.t.size(), 3u);
  EXPECT_EQ(a.p[1], Vec3(1, 2, -1.5));
  EXPECT_TRUE(a.yaw.empty());
  EXPECT_FALSE(a.has_derivatives());
  // Columns after the position in any order.
  const SampledPath b = parse_reference_csv(
      "t,x,y,z,sx,sy,sz,yaw,vx,vy,vz,ax,ay,az,jx,jy,jz\n"
      "0,1,2,3,13,14,15,0.5,4,5,6,7,8,9,10,11,12\n"
      "1,1,2,3,13,14,15,0.6,4,5,6,7,8,9,10,11,12\n",
      "b.csv");
  ASSERT_TRUE(b.has_derivatives());
  EXPECT_EQ(b.yaw, (std::vector<double>{0.5, 0.6}));
  EXPECT_EQ(b.derivatives[0][0], Vec3(4, 5, 6));
  EXPECT_EQ(b.derivatives[1][0], Vec3(7, 8, 9));
  EXPECT_EQ(b.derivatives[2][0], Vec3(10, 11, 12));
  EXPECT_EQ(b.derivatives[3][1], Vec3(13, 14, 15));
}

TEST(ReferenceCsv, MalformedFilesAreNamedPrecisely) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"", "path.csv:1:1: reference CSV: expected the header"},
      {"t,x,y\n0,1,2\n", "path.csv:1:6: reference CSV: expected the header"},
      {"t,x,z,y\n", "path.csv:1:5: reference CSV: expected the header"},
      {"t,x,y,z,w\n", "path.csv:1:9: reference CSV: expected the header t,x,y,z[,yaw][,vx"},
      {"t,x,y,z,yaw,yaw\n", "'yaw' twice"},
      {"t,x,y,z,vx,vy,vz\n", "missing ax,ay,az,jx,jy,jz,sx,sy,sz"},
      {"t,x,y,z\n0,1,2\n",
       "path.csv:2:6: reference CSV: expected 4 columns as in the header, got 3"},
      {"t,x,y,z\n0,1,2,3,4\n", "path.csv:2:9: reference CSV: expected 4 columns"},
      {"t,x,y,z\n0,1,abc,3\n",
       "path.csv:2:5: reference CSV: expected a finite number in column 'y'"},
      {"t,x,y,z\n0,1,inf,3\n", "finite number in column 'y', got 'inf'"},
      {"t,x,y,z\n0,1,1e999,3\n", "got '1e999'"},
      {"t,x,y,z\n0,1,2,3\n0,1,2,3\n",
       "path.csv:3:1: reference CSV: expected a time t greater than"},
      {"t,x,y,z\n0,1,2,3\n", "at least two data rows"},
      {"t,x,y,z\n", "at least two data rows"},
      {"# only a comment\n\n", "expected the header t,x,y,z[,yaw]"},
      // Control characters are named with their line and column (io/csv.hpp's rules).
      {"t,x,y,z\n0,1,\r2,3\n",
       "path.csv:2:5: reference CSV: expected text fields separated by "
       "commas (no control characters), got the control character "
       "\\x0d (carriage return)"},
      {
          "t,x,y,z\n0,1,2,3\x1b\n",
          "path.csv:2:8:",
      },
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find(c.expected), std::string::npos) << "input:\n" << c.text << "\ngot: " << e;
  }
}

TEST(ReferenceCsv, ANulByteAndAByteOrderMark) {
  const std::string nul = error_of(std::string("t,x,y,z\n0,1,2") + '\0' + ",3\n");
  EXPECT_NE(nul.find("path.csv:2:6: reference CSV: expected text fields"), std::string::npos)
      << nul;
  EXPECT_NE(nul.find("\\x00 (NUL)"), std::string::npos) << nul;
  // A UTF-8 byte-order mark before the header is skipped.
  const SampledPath p = parse_reference_csv("\xEF\xBB\xBFt,x,y,z\n0,0,0,-1\n1,1,0,-1\n", "b.csv");
  EXPECT_EQ(p.t.size(), 2u);
}

TEST(ReferenceCsv, LoadsThroughTheCheckedReader) {
  const auto dir = std::filesystem::temp_directory_path() / "dobibs_reference_csv_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / "ref.csv";
  {
    std::ofstream o(file);
    o << "t,x,y,z,yaw\n0,0,0,-1,0\n1,1,0,-1,0.1\n";
  }
  const SampledPath p = load_reference_csv(file.string());
  EXPECT_EQ(p.t.size(), 2u);
  EXPECT_EQ(p.yaw.size(), 2u);
  try {
    load_reference_csv((dir / "missing.csv").string());
    ADD_FAILURE() << "a missing file loaded";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.csv: no such file"), std::string::npos)
        << e.what();
  }
  try {
    load_reference_csv(dir.string());
    ADD_FAILURE() << "a directory loaded";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  // The file is read through the safe reader: its byte-order mark is skipped there too.
  {
    std::ofstream o(dir / "bom.csv", std::ios::binary);
    o << "\xEF\xBB\xBFt,x,y,z\r\n0,0,0,-1\r\n1,1,0,-1\r\n";
  }
  EXPECT_EQ(load_reference_csv((dir / "bom.csv").string()).t.size(), 2u);
  std::filesystem::remove_all(dir);
}

// IMU CSV reader/writer (ahrs/eval/imu_csv.hpp): columns by name, gz, every error class with its
// line number, NaN rows counted and still returned.
#include "ahrs/eval/imu_csv.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

namespace ahrs::eval {
namespace {

namespace fs = std::filesystem;

class ImuCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ahrs_imu_csv_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::string write_gz(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    gzFile f = gzopen(path.c_str(), "wb");
    EXPECT_NE(f, nullptr);
    EXPECT_EQ(gzwrite(f, text.data(), static_cast<unsigned>(text.size())),
              static_cast<int>(text.size()));
    gzclose(f);
    return path;
  }
  /// Reads all rows; returns the error text ("" when ok).
  std::string read_all(const std::string& path, ImuCsvFile& out,
                       const std::vector<std::string>& extra = {}) {
    auto r = read_imu_csv(path, extra);
    if (!r) return r.message();
    out = std::move(*r);
    return "";
  }

  fs::path dir_;
};

constexpr const char* kHeader9 = "t,ax,ay,az,gx,gy,gz,mx,my,mz\n";

TEST_F(ImuCsvTest, ColumnsInAnyOrderWithExtraColumnsIgnored) {
  // GIVEN a file whose columns are shuffled and interleaved with unknown ones
  const std::string path = write("shuffled.csv",
                                 "gz,foo,t,ax,mz,ay,az,gx,gy,mx,my,bar\n"
                                 "6,x,0.5,1,9,2,3,4,5,7,8,whatever\n"
                                 "-6,y,0.75,-1,-9,-2,-3,-4,-5,-7,-8,\n");
  ImuCsvFile f;
  // WHEN it is read
  ASSERT_EQ(read_all(path, f), "");
  // THEN every value lands in its named field, whatever the order
  ASSERT_EQ(f.rows.size(), 2u);
  EXPECT_TRUE(f.has_mag);
  const ImuCsvRow& r = f.rows[0];
  EXPECT_EQ(r.t_s, 0.5);
  EXPECT_EQ(r.accel_mps2, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(r.gyro_radps, (std::array<double, 3>{4, 5, 6}));
  EXPECT_EQ(r.mag, (std::array<double, 3>{7, 8, 9}));
  EXPECT_TRUE(r.finite);
  EXPECT_TRUE(r.has_mag);
  EXPECT_EQ(r.line, 2u);
  EXPECT_EQ(f.rows[1].accel_mps2[0], -1.0);
  EXPECT_EQ(f.rows[1].mag[2], -9.0);
  EXPECT_EQ(f.rows[1].line, 3u);
}

TEST_F(ImuCsvTest, SixAxisFileHasNoMag) {
  const std::string path = write("six.csv", "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n");
  ImuCsvFile f;
  ASSERT_EQ(read_all(path, f), "");
  EXPECT_FALSE(f.has_mag);
  ASSERT_EQ(f.rows.size(), 1u);
  EXPECT_FALSE(f.rows[0].has_mag);
  EXPECT_TRUE(f.rows[0].finite);
  EXPECT_EQ(f.rows[0].accel_mps2[2], 6.0);
}

TEST_F(ImuCsvTest, CrLfBlankLinesSpacesPlusSignsAndNoFinalNewline) {
  const std::string path = write(
      "crlf.csv", " t , ax,ay,az,gx,gy,gz\r\n\r\n0, +1 ,2e0,3,4,5,6\r\n\n1,1.5E-3,-2,3,4,5,6");
  ImuCsvFile f;
  ASSERT_EQ(read_all(path, f), "");
  ASSERT_EQ(f.rows.size(), 2u);
  EXPECT_EQ(f.rows[0].accel_mps2[0], 1.0);
  EXPECT_EQ(f.rows[0].accel_mps2[1], 2.0);
  EXPECT_EQ(f.rows[0].line, 3u);
  EXPECT_EQ(f.rows[1].accel_mps2[0], 1.5e-3);
  EXPECT_EQ(f.rows[1].gyro_radps[2], 6.0);
  EXPECT_EQ(f.rows[1].line, 5u);
}

TEST_F(ImuCsvTest, GzipAcceptedAndIdenticalToPlain) {
  const std::string text = std::string(kHeader9) +
                           "0,0.1,0.2,9.81,0.01,0.02,0.03,20,1,40\n"
                           "0.0035,0.11,0.21,9.8,0.011,0.021,0.031,21,2,41\n";
  ImuCsvFile plain, gz;
  ASSERT_EQ(read_all(write("a.csv", text), plain), "");
  ASSERT_EQ(read_all(write_gz("a.csv.gz", text), gz), "");
  ASSERT_EQ(gz.rows.size(), 2u);
  ASSERT_EQ(plain.rows.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(gz.rows[i].t_s, plain.rows[i].t_s);
    EXPECT_EQ(gz.rows[i].accel_mps2, plain.rows[i].accel_mps2);
    EXPECT_EQ(gz.rows[i].gyro_radps, plain.rows[i].gyro_radps);
    EXPECT_EQ(gz.rows[i].mag, plain.rows[i].mag);
  }
  EXPECT_EQ(gz.rows[1].mag[2], 41.0);
}

TEST_F(ImuCsvTest, WriterRoundTripsExactlyAcrossManyChunks) {
  // GIVEN 20000 rows of random values (several MB: the reader refills its buffer many times,
  // so lines straddle chunk boundaries), written compressed and plain
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 3.0);
  std::vector<ImuCsvRow> rows(20000);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ImuCsvRow& r = rows[i];
    r.t_s = static_cast<double>(i) / 285.7142857;
    for (int k = 0; k < 3; ++k) {
      r.accel_mps2[k] = n(rng);
      r.gyro_radps[k] = n(rng) * 1e-3;
      r.mag[k] = n(rng) * 1e5;
    }
    r.has_mag = true;
  }
  for (const char* name : {"round.csv.gz", "round.csv"}) {
    const std::string path = (dir_ / name).string();
    ImuCsvWriter w;
    ASSERT_TRUE(w.open(path, true).ok());
    for (const ImuCsvRow& r : rows) ASSERT_TRUE(w.write(r).ok());
    ASSERT_TRUE(w.close().ok());
    // THEN reading gives back exactly the same doubles (shortest round-trip formatting)
    ImuCsvFile f;
    ASSERT_EQ(read_all(path, f), "");
    ASSERT_EQ(f.rows.size(), rows.size()) << name;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      ASSERT_EQ(f.rows[i].t_s, rows[i].t_s) << name << " row " << i;
      ASSERT_EQ(f.rows[i].accel_mps2, rows[i].accel_mps2) << name << " row " << i;
      ASSERT_EQ(f.rows[i].gyro_radps, rows[i].gyro_radps) << name << " row " << i;
      ASSERT_EQ(f.rows[i].mag, rows[i].mag) << name << " row " << i;
    }
  }
  // AND the .gz one really is gzip (magic bytes), the other not
  std::ifstream gz((dir_ / "round.csv.gz").string(), std::ios::binary);
  unsigned char magic[2] = {};
  gz.read(reinterpret_cast<char*>(magic), 2);
  EXPECT_EQ(magic[0], 0x1f);
  EXPECT_EQ(magic[1], 0x8b);
  EXPECT_LT(fs::file_size(dir_ / "round.csv.gz"), fs::file_size(dir_ / "round.csv"));
}

TEST_F(ImuCsvTest, MissingColumnsNamedWithLine1) {
  const std::string path = write("missing.csv", "t,ax,ay,az,gx,gz\n0,1,2,3,4,5\n");
  ImuCsvFile f;
  const std::string err = read_all(path, f);
  EXPECT_NE(err.find(path + ":1: missing column(s): gy"), std::string::npos) << err;
}

TEST_F(ImuCsvTest, PartialMagnetometerIsAnError) {
  const std::string path = write("partial.csv", "t,ax,ay,az,gx,gy,gz,mx\n0,1,2,3,4,5,6,7\n");
  ImuCsvFile f;
  const std::string err = read_all(path, f);
  EXPECT_NE(err.find(":1: missing column(s): my, mz"), std::string::npos) << err;
}

TEST_F(ImuCsvTest, DuplicateColumnIsAnError) {
  const std::string path = write("dup.csv", "t,ax,ay,az,gx,gy,gz,ax\n0,1,2,3,4,5,6,7\n");
  ImuCsvFile f;
  const std::string err = read_all(path, f);
  EXPECT_NE(err.find(":1: duplicate column 'ax'"), std::string::npos) << err;
}

TEST_F(ImuCsvTest, NonNumericFieldNamesLineColumnAndText) {
  const std::string path = write("text.csv", std::string(kHeader9) +
                                                 "0,1,2,3,4,5,6,7,8,9\n"
                                                 "1,1,2,3,4,abc,6,7,8,9\n");
  ImuCsvFile f;
  const std::string err = read_all(path, f);
  EXPECT_NE(err.find(path + ":3: column 'gy' (field 6): 'abc' is not a number"), std::string::npos)
      << err;
  // Trailing garbage after a number is not a number either.
  ImuCsvFile g;
  const std::string err2 =
      read_all(write("text2.csv", std::string(kHeader9) + "0,1,2,3,4,5,6,7,8,9x\n"), g);
  EXPECT_NE(err2.find(":2: column 'mz' (field 10): '9x' is not a number"), std::string::npos)
      << err2;
}

TEST_F(ImuCsvTest, WrongFieldCountNamesLine) {
  const std::string path = write("short.csv", std::string(kHeader9) +
                                                  "0,1,2,3,4,5,6,7,8,9\n"
                                                  "1,1,2,3,4,5,6,7,8,9\n"
                                                  "2,1,2,3,4,5,6,7,8\n");
  ImuCsvFile f;
  const std::string err = read_all(path, f);
  EXPECT_NE(err.find(path + ":4: 9 fields, but the header has 10 columns"), std::string::npos)
      << err;
  const std::string err2 =
      read_all(write("long.csv", std::string(kHeader9) + "0,1,2,3,4,5,6,7,8,9,10\n"), f);
  EXPECT_NE(err2.find(":2: 11 fields"), std::string::npos) << err2;
}

TEST_F(ImuCsvTest, NonIncreasingTimeNamesLine) {
  ImuCsvFile f;
  const std::string equal =
      read_all(write("eq.csv", std::string(kHeader9) + "0,1,2,3,4,5,6,7,8,9\n"
                                                       "0.5,1,2,3,4,5,6,7,8,9\n"
                                                       "0.5,1,2,3,4,5,6,7,8,9\n"),
               f);
  EXPECT_NE(equal.find(":4: time 0.5 s does not increase (previous row: 0.5 s)"), std::string::npos)
      << equal;
  const std::string back =
      read_all(write("back.csv", std::string(kHeader9) + "1,1,2,3,4,5,6,7,8,9\n"
                                                         "0.25,1,2,3,4,5,6,7,8,9\n"),
               f);
  EXPECT_NE(back.find(":3: time 0.25 s does not increase"), std::string::npos) << back;
}

// Found by fuzz_imu_csv (crash inputs tests/fuzz/corpus/fuzz_imu_csv/underflow, overflow): a
// number beyond double's range read as NaN, so "1e-400" (zero to any sensor) made its row
// non-finite and the filter dropped it. It reads as strtod reads it: +-0 below the range,
// +-inf above.
TEST_F(ImuCsvTest, NumbersBeyondDoubleRangeReadAsStrtodReadsThem) {
  const std::string path = write("range.csv",
                                 "t,ax,ay,az,gx,gy,gz\n"
                                 "0,1e-400,-1e-400,0,0,0,0\n"
                                 "1,1e400,-1e999,0,0,0,0\n");
  ImuCsvFile f;
  ASSERT_EQ(read_all(path, f), "");
  ASSERT_EQ(f.rows.size(), 2u);
  EXPECT_EQ(f.rows[0].accel_mps2[0], 0.0);
  EXPECT_FALSE(std::signbit(f.rows[0].accel_mps2[0]));
  EXPECT_EQ(f.rows[0].accel_mps2[1], 0.0);
  EXPECT_TRUE(std::signbit(f.rows[0].accel_mps2[1]));
  EXPECT_TRUE(f.rows[0].finite);
  EXPECT_EQ(f.rows[1].accel_mps2[0], std::numeric_limits<double>::infinity());
  EXPECT_EQ(f.rows[1].accel_mps2[1], -std::numeric_limits<double>::infinity());
  EXPECT_FALSE(f.rows[1].finite);
  EXPECT_EQ(f.stats.non_finite_rows, 1u);
}

TEST_F(ImuCsvTest, NanAndEmptyRowsAreReturnedAndCounted) {
  // GIVEN rows with NaN, empty and infinite required fields, and one with only mag missing
  const std::string path = write("nan.csv", std::string(kHeader9) +
                                                "0,1,2,3,4,5,6,7,8,9\n"
                                                "0.1,nan,2,3,4,5,6,7,8,9\n"
                                                "0.2,1,2,3,,5,6,7,8,9\n"
                                                "0.3,1,2,3,4,5,inf,7,8,9\n"
                                                "0.4,1,2,3,4,5,6,NaN,,9\n"
                                                "nan,1,2,3,4,5,6,7,8,9\n"
                                                "0.5,1,2,3,4,5,6,7,8,9\n");
  ImuCsvFile f;
  ASSERT_EQ(read_all(path, f), "");
  // THEN every row comes back, in order, flagged
  ASSERT_EQ(f.rows.size(), 7u);
  const bool finite[] = {true, false, false, false, true, false, true};
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(f.rows[i].finite, finite[i]) << "row " << i;
    EXPECT_EQ(f.rows[i].line, i + 2);
  }
  EXPECT_TRUE(std::isnan(f.rows[2].gyro_radps[0]));
  EXPECT_FALSE(f.rows[4].has_mag);
  EXPECT_TRUE(f.rows[0].has_mag);
  EXPECT_EQ(f.stats.rows, 7u);
  EXPECT_EQ(f.stats.non_finite_rows, 4u);
  EXPECT_EQ(f.stats.mag_missing_rows, 1u);
}

TEST_F(ImuCsvTest, TimeCheckSkipsNanTimeButComparesWithLastFiniteTime) {
  ImuCsvFile f;
  ASSERT_EQ(read_all(write("ok.csv", std::string(kHeader9) + "0.1,1,2,3,4,5,6,7,8,9\n"
                                                             ",1,2,3,4,5,6,7,8,9\n"
                                                             "0.2,1,2,3,4,5,6,7,8,9\n"),
                     f),
            "");
  EXPECT_EQ(f.rows.size(), 3u);
  const std::string err =
      read_all(write("bad.csv", std::string(kHeader9) + "0.4,1,2,3,4,5,6,7,8,9\n"
                                                        "nan,1,2,3,4,5,6,7,8,9\n"
                                                        "0.35,1,2,3,4,5,6,7,8,9\n"),
               f);
  EXPECT_NE(err.find(":4: time 0.35 s does not increase (previous row: 0.4 s)"), std::string::npos)
      << err;
}

TEST_F(ImuCsvTest, ExtraColumnsRequestedByName) {
  const std::string path = write("gt.csv",
                                 "t,ax,ay,az,gx,gy,gz,qw,qx,qy,qz,valid\n"
                                 "0,1,2,3,4,5,6,1,0,0,0,0\n"
                                 "1,1,2,3,4,5,6,nan,,NaN,nan,1\n");
  ImuCsvFile f;
  ASSERT_EQ(read_all(path, f, {"valid", "qw", "qz"}), "");
  ASSERT_EQ(f.rows.size(), 2u);
  EXPECT_EQ(f.rows[0].extra, (std::vector<double>{0, 1, 0}));
  EXPECT_EQ(f.rows[1].extra[0], 1.0);
  EXPECT_TRUE(std::isnan(f.rows[1].extra[1]));
  EXPECT_TRUE(f.rows[1].finite);  // NaN in extra columns does not make the IMU row non-finite
  const std::string err = read_all(path, f, {"qw", "nope"});
  EXPECT_NE(err.find(":1: missing column(s): nope"), std::string::npos) << err;
}

TEST_F(ImuCsvTest, EmptyAndMissingFiles) {
  ImuCsvFile f;
  const std::string empty = read_all(write("empty.csv", ""), f);
  EXPECT_NE(empty.find("empty file"), std::string::npos) << empty;
  const std::string path = (dir_ / "does_not_exist.csv").string();
  const std::string missing = read_all(path, f);
  EXPECT_NE(missing.find(path + ": cannot open"), std::string::npos) << missing;
  // A header only: a valid file with zero rows.
  EXPECT_EQ(read_all(write("header.csv", kHeader9), f), "");
  EXPECT_TRUE(f.rows.empty());
}

TEST_F(ImuCsvTest, TruncatedGzipIsAnErrorNotASilentShortFile) {
  std::string text = kHeader9;
  for (int i = 0; i < 20000; ++i) {
    text +=
        std::to_string(i) + ",0.1,0.2,9.81,0.01,0.02,0.03," + std::to_string(i % 97) + ",1,40\n";
  }
  const std::string path = write_gz("trunc.csv.gz", text);
  fs::resize_file(path, fs::file_size(path) / 2);
  ImuCsvFile f;
  const std::string err = read_all(path, f);
  EXPECT_NE(err.find(path + ":"), std::string::npos) << err;
  EXPECT_NE(err.find("read error"), std::string::npos) << err;
}

TEST_F(ImuCsvTest, StreamingReaderReportsStatsAndEnd) {
  const std::string path = write("s.csv", std::string(kHeader9) +
                                              "0,1,2,3,4,5,6,7,8,9\n"
                                              "1,nan,2,3,4,5,6,7,8,9\n");
  ImuCsvReader r;
  const auto opened = r.open(path);
  ASSERT_TRUE(opened.ok()) << opened.error();
  EXPECT_TRUE(r.file_has_mag());
  EXPECT_EQ(r.columns().size(), 10u);
  ImuCsvRow row;
  host::Expected<bool> a = r.next(row);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(*a);
  host::Expected<bool> b = r.next(row);
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(*b);
  EXPECT_FALSE(row.finite);
  host::Expected<bool> end = r.next(row);
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(*end);
  EXPECT_EQ(r.stats().rows, 2u);
  EXPECT_EQ(r.stats().non_finite_rows, 1u);
}

}  // namespace
}  // namespace ahrs::eval

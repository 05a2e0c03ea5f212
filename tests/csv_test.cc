// Torque schedules and whole-or-nothing output files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scara/common/error.h"
#include "scara/io/csv.h"

namespace scara {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

void ExpectError(const std::string& text, const std::string& fragment) {
  const std::string path = WriteTemp("scara_csv_test.csv", text);
  try {
    ReadTorqueCsv(path);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(TorqueCsv, ReadsAndHoldsEachRow) {
  const TorqueSchedule s = ReadTorqueCsv(WriteTemp("scara_ok.csv", "t,tau1,tau2\n0.1,1,2\n0.5, -3 ,4\n"));
  ASSERT_EQ(s.t.size(), 2u);
  EXPECT_EQ(s.At(0.0), Eigen::Vector2d(0, 0));  // zero before the first row
  EXPECT_EQ(s.At(0.1), Eigen::Vector2d(1, 2));
  EXPECT_EQ(s.At(0.49), Eigen::Vector2d(1, 2));
  EXPECT_EQ(s.At(9.0), Eigen::Vector2d(-3, 4));
  EXPECT_EQ(s.NextChangeAfter(0.1), 0.5);
  EXPECT_TRUE(std::isinf(s.NextChangeAfter(0.5)));
}

TEST(TorqueCsv, RejectsBadFiles) {
  ExpectError("", "empty");
  ExpectError("time,tau1,tau2\n0,1,2\n", "expected the header 't,tau1,tau2'");
  ExpectError("t,tau1,tau2\n0,1\n", ":2: expected 3 fields");
  ExpectError("t,tau1,tau2\n0,1,x\n", ":2: column 'tau2': expected a number, got 'x'");
  ExpectError("t,tau1,tau2\n0,1,2\n0,1,2\n", ":3: column 't': times must increase strictly");
  ExpectError("t,tau1,tau2\n0,nan,2\n", "column 'tau1': expected a finite number");
  ExpectError("t,tau1,tau2\n-1,1,2\n", "times must be >= 0");
  ExpectError("t,tau1,tau2\n0,1.5abc,2\n", "column 'tau1': expected a number");
  EXPECT_THROW(ReadTorqueCsv("/nonexistent/t.csv"), Error);
}

TEST(AtomicFileWriter, WritesWholeOrNothing) {
  const std::string path = (std::filesystem::temp_directory_path() / "scara_atomic.csv").string();
  std::filesystem::remove(path);
  {
    AtomicFileWriter w(path);
    w.stream() << "partial";
    EXPECT_FALSE(std::filesystem::exists(path));  // not before Commit()
  }  // destroyed without Commit(): nothing appears, no temporary file remains
  EXPECT_FALSE(std::filesystem::exists(path));
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::temp_directory_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".scara_atomic.csv.tmp"), std::string::npos);
  }
  {
    AtomicFileWriter w(path);
    w.stream() << "whole\n";
    w.Commit();
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "whole");
  EXPECT_THROW(AtomicFileWriter("/nonexistent/dir/out.csv"), Error);
}

}  // namespace
}  // namespace scara

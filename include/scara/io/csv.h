// CSV input and output for the command line: torque schedules in, logs out.
#pragma once

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace scara {

// A piecewise-constant joint torque schedule: row i holds from t[i] until t[i+1]; zero before t[0].
struct TorqueSchedule {
  std::vector<double> t;             // s, strictly increasing
  std::vector<Eigen::Vector2d> tau;  // N m, joint side
  Eigen::Vector2d At(double time) const;
  // The first change time strictly after `time`, or +infinity.
  double NextChangeAfter(double time) const;
};

// A CSV file under a fixed header; line[i] is the file line of rows[i] (for error messages).
struct CsvTable {
  std::string path;
  std::vector<std::string> comments;  // the lines before the header that start with '#', without "# "
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> line;
  // The field as a finite number; throws scara::Error naming the file, the line, the column and the rule.
  double Number(std::size_t row, std::size_t column) const;
};

// Reads a CSV whose header is exactly `columns` (after any comment lines starting with '#') and whose rows
// have that many fields. Throws scara::Error
// naming the file and the line; a wrong header is reported as "not a <what>".
CsvTable ReadCsvTable(const std::string& path, const std::vector<std::string>& columns,
                      const std::string& what);

// Reads a CSV with the header `t,tau1,tau2`. Throws scara::Error naming the file, the line and the rule
// (header, number of fields, numbers, finite values, increasing times) on any problem.
TorqueSchedule ReadTorqueCsv(const std::string& path);

// Writes a file whole or not at all: rows go to a temporary file beside the target, which Commit() renames
// into place. A writer destroyed without Commit() (e.g. by an exception) removes the temporary file.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  std::ostream& stream() { return out_; }
  void Commit();

 private:
  std::string path_;
  std::string temp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

// The outputs of one command: each Add() opens an AtomicFileWriter, and Commit() renames them all into place
// once everything is written; destroyed without Commit() (an exception), it leaves none behind.
class OutputFiles {
 public:
  std::ostream& Add(const std::string& path);
  void Commit();

 private:
  std::vector<std::unique_ptr<AtomicFileWriter>> files_;
};

}  // namespace scara

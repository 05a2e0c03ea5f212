#include "scara/io/csv.h"

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>

#include "scara/common/error.h"

namespace scara {

Eigen::Vector2d TorqueSchedule::At(double time) const {
  Eigen::Vector2d out = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < t.size() && t[i] <= time; ++i) out = tau[i];
  return out;
}

double TorqueSchedule::NextChangeAfter(double time) const {
  for (double ti : t) {
    if (ti > time) return ti;
  }
  return std::numeric_limits<double>::infinity();
}

namespace {
std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string field;
  while (std::getline(ss, field, ',')) out.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}
}  // namespace

CsvTable ReadCsvTable(const std::string& path, const std::vector<std::string>& columns,
                      const std::string& what) {
  std::ostringstream expected;
  for (std::size_t i = 0; i < columns.size(); ++i) expected << (i ? "," : "") << columns[i];
  std::ifstream in(path);
  SCARA_THROW_UNLESS(in.good(), path << ": cannot read the " << what);
  std::string line;
  CsvTable table;
  table.path = path;
  table.columns = columns;
  int line_no = 0;
  bool have_line = false;
  while ((have_line = static_cast<bool>(std::getline(in, line)))) {
    ++line_no;
    if (line.empty() || line[0] != '#') break;
    std::string text = line.substr(1);
    if (!text.empty() && text[0] == ' ') text.erase(0, 1);
    table.comments.push_back(Trim(text));
  }
  SCARA_THROW_UNLESS(have_line, path << ":" << line_no + 1 << ": the " << what << " is empty; expected the header "
                                     << expected.str());
  SCARA_THROW_UNLESS(SplitCsv(line) == columns, path << ":" << line_no << ": not a " << what
                                                     << ": expected the header '" << expected.str() << "', got '"
                                                     << Trim(line) << "'");
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    std::vector<std::string> fields = SplitCsv(line);
    SCARA_THROW_UNLESS(fields.size() == columns.size(), path << ":" << line_no << ": expected "
                                                             << columns.size() << " fields ("
                                                             << expected.str() << "), got " << fields.size());
    table.rows.push_back(std::move(fields));
    table.line.push_back(line_no);
  }
  return table;
}

double CsvTable::Number(std::size_t row, std::size_t column) const {
  const std::string& field = rows.at(row).at(column);
  std::size_t used = 0;
  bool ok = !field.empty();
  double v = 0;
  try {
    v = std::stod(field, &used);
  } catch (const std::exception&) {
    ok = false;
  }
  SCARA_THROW_UNLESS(ok && used == field.size(), path << ":" << line[row] << ": column '" << columns[column]
                                                      << "': expected a number, got '" << field << "'");
  SCARA_THROW_UNLESS(std::isfinite(v), path << ":" << line[row] << ": column '" << columns[column]
                                            << "': expected a finite number, got '" << field << "'");
  return v;
}

TorqueSchedule ReadTorqueCsv(const std::string& path) {
  const CsvTable table = ReadCsvTable(path, {"t", "tau1", "tau2"}, "torque file");
  TorqueSchedule schedule;
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const double t = table.Number(i, 0);
    SCARA_THROW_UNLESS(t >= 0, path << ":" << table.line[i] << ": column 't': times must be >= 0 s, got " << t);
    SCARA_THROW_UNLESS(schedule.t.empty() || t > schedule.t.back(),
                       path << ":" << table.line[i] << ": column 't': times must increase strictly, got " << t
                            << " after " << schedule.t.back());
    schedule.t.push_back(t);
    schedule.tau.emplace_back(table.Number(i, 1), table.Number(i, 2));
  }
  return schedule;
}

AtomicFileWriter::AtomicFileWriter(const std::string& path) : path_(path) {
  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  SCARA_THROW_UNLESS(std::filesystem::is_directory(dir),
                     path << ": cannot write the output, the folder '" << dir.string() << "' does not exist");
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on `"." + std::string&&`.
  std::string name = ".";
  name.append(target.filename().string()).append(".tmp.").append(std::to_string(::getpid()));
  temp_path_ = (dir / name).string();
  out_.open(temp_path_);
  SCARA_THROW_UNLESS(out_.good(), path << ": cannot write the output (temporary file " << temp_path_ << ")");
  out_.precision(10);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!committed_) {
    out_.close();
    std::remove(temp_path_.c_str());
  }
}

std::ostream& OutputFiles::Add(const std::string& path) {
  files_.push_back(std::make_unique<AtomicFileWriter>(path));
  return files_.back()->stream();
}

void OutputFiles::Commit() {
  for (auto& f : files_) f->Commit();
}

void AtomicFileWriter::Commit() {
  out_.flush();
  SCARA_THROW_UNLESS(out_.good(), path_ << ": writing the output failed");
  out_.close();
  std::error_code ec;
  std::filesystem::rename(temp_path_, path_, ec);
  SCARA_THROW_UNLESS(!ec, path_ << ": cannot move the output into place: " << ec.message());
  committed_ = true;
}

}  // namespace scara

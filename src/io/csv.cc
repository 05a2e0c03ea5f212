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

TorqueSchedule ReadTorqueCsv(const std::string& path) {
  std::ifstream in(path);
  SCARA_THROW_UNLESS(in.good(), path << ": cannot read the torque file");
  std::string line;
  SCARA_THROW_UNLESS(std::getline(in, line),
                     path << ":1: the torque file is empty; expected the header t,tau1,tau2");
  const std::vector<std::string> header = SplitCsv(line);
  SCARA_THROW_UNLESS(header == (std::vector<std::string>{"t", "tau1", "tau2"}),
                     path << ":1: expected the header 't,tau1,tau2', got '" << Trim(line) << "'");
  TorqueSchedule schedule;
  const char* names[3] = {"t", "tau1", "tau2"};
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    const std::vector<std::string> fields = SplitCsv(line);
    SCARA_THROW_UNLESS(fields.size() == 3,
                       path << ":" << line_no << ": expected 3 fields (t,tau1,tau2), got " << fields.size());
    double v[3];
    for (int i = 0; i < 3; ++i) {
      std::size_t used = 0;
      bool ok = !fields[i].empty();
      try {
        v[i] = std::stod(fields[i], &used);
      } catch (const std::exception&) {
        ok = false;
      }
      SCARA_THROW_UNLESS(ok && used == fields[i].size(), path << ":" << line_no << ": column '" << names[i]
                                                              << "': expected a number, got '" << fields[i]
                                                              << "'");
      SCARA_THROW_UNLESS(std::isfinite(v[i]), path << ":" << line_no << ": column '" << names[i]
                                                   << "': expected a finite number, got '" << fields[i]
                                                   << "'");
    }
    SCARA_THROW_UNLESS(v[0] >= 0,
                       path << ":" << line_no << ": column 't': times must be >= 0 s, got " << v[0]);
    SCARA_THROW_UNLESS(schedule.t.empty() || v[0] > schedule.t.back(),
                       path << ":" << line_no << ": column 't': times must increase strictly, got " << v[0]
                            << " after " << schedule.t.back());
    schedule.t.push_back(v[0]);
    schedule.tau.emplace_back(v[1], v[2]);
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

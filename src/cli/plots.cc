#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.h"

namespace scara::cli {
namespace {
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

bool DrawPlots(const std::string& script, const std::vector<std::string>& args) {
  const char* dir_env = std::getenv("SCARA_SCRIPTS_DIR");
  const std::string dir = dir_env != nullptr ? dir_env : SCARA_SCRIPTS_DIR;
  const char* python_env = std::getenv("SCARA_PYTHON");
  const std::string python = python_env != nullptr ? python_env : "/usr/bin/python3";
  const std::string path = dir + "/" + script;
  std::ostringstream cmd;
  cmd << Quote(python) << " " << Quote(path);
  for (const std::string& a : args) cmd << " " << Quote(a);
  if (!std::filesystem::exists(path)) {
    std::cerr << "note: plots not drawn: " << path << " not found (set SCARA_SCRIPTS_DIR); the data are written\n";
    return false;
  }
  if (std::system(cmd.str().c_str()) != 0) {
    std::cerr << "note: plots not drawn: `" << cmd.str()
              << "` failed (matplotlib needs Debian's python3-matplotlib; set SCARA_PYTHON); the data are "
                 "written\n";
    return false;
  }
  return true;
}

}  // namespace scara::cli

// The experiment files the project ships (experiments/*.yaml and experiments/demo/*.yaml) expand: every case's
// resolved robot file and scenario pass their own rules against the source tree's config/scara.yaml, so a
// change of the robot file or of its rules that breaks a shipped campaign fails here, before a campaign is
// started. Tier campaign: the full files resolve about 2000 cases (4 s).
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "scara/params/experiment_file.h"

namespace scara {
namespace {

TEST(ExperimentFile, EveryShippedExperimentExpands) {
  int files = 0;
  for (const std::string folder : {"/experiments", "/experiments/demo"}) {
    for (const auto& entry : std::filesystem::directory_iterator(std::string(SCARA_SOURCE_DIR) + folder)) {
      if (entry.path().extension() != ".yaml") continue;
      ++files;
      SCOPED_TRACE(entry.path().string());
      const ExperimentFile e = LoadExperimentFile(entry.path().string(), {"lqr", "mpc"});
      EXPECT_FALSE(ExpandCases(e).empty());
    }
  }
  EXPECT_GE(files, 16);
}

}  // namespace
}  // namespace scara

// The source revision the program was built from: `git describe --always --dirty --abbrev=12` of the
// source tree at build time (cmake/write_revision.cmake), or "unknown" outside a git checkout. Campaign
// folders record it so that every result names the code that produced it.
#pragma once

namespace scara {

const char* SourceRevision();

}  // namespace scara
